"""Figures a person would rather look at than read (matplotlib, no display needed)."""

from __future__ import annotations

from collections.abc import Sequence
import gc
from pathlib import Path

import matplotlib
import numpy as np

matplotlib.use('Agg')
# Agg draws a line in pieces of at most this many vertices: in one piece, the 200,000 points
# of a phase portrait took about 800 MB of render buffers (about 80 MB in pieces)
matplotlib.rcParams['agg.path.chunksize'] = 10_000
import matplotlib.pyplot as plt  # noqa: E402

# Force histories show this much of the end of a run: a few mesh cycles.
FORCE_WINDOW_SECONDS = 0.005
# Phase portraits are 2-D histograms of this many bins a side at most: enough to resolve the
# folds of the chaotic attractor, few enough that every bin of a periodic orbit holds samples.
PHASE_BINS = 250


def plot_runs(runs: Sequence, path: str | Path, title: str = '') -> Path:
    """One row per run: phase portrait, Poincare map, force history."""
    fig, axes = plt.subplots(len(runs), 3, figsize=(13, 3.4 * len(runs)), squeeze=False)
    for row, run in zip(axes, runs):
        a = run.arrays
        contact = 'no separation' if run.contact == 'none' else f'{run.contact} impacts'
        label = f'T_a = {run.amplitude:g} N m, {contact}'
        draw_phase_portrait(row[0], a['x'], a['x_dot'])
        for edge in (-1, 1):
            row[0].axvline(edge, color='grey', lw=0.8, ls='--')
        row[0].set(xlabel='x = delta / b', ylabel="x' (d x / d tau)",
                   title=f'phase portrait, {label}')
        row[1].plot(a['strobe_x'], a['strobe_x_dot'], '.', ms=2, color='tab:red')
        row[1].set(xlabel='x at strobe', ylabel="x' at strobe",
                   title=f'Poincare map ({len(a["strobe_x"])} strobes)')
        _at_least(row[1], a['strobe_x'], a['strobe_x_dot'], span=0.1)
        recent = a['time'] >= (a['time'][-1] - FORCE_WINDOW_SECONDS if len(a['time']) else 0)
        row[2].plot(1e3 * a['time'][recent], a['force'][recent], lw=0.6, color='tab:green')
        row[2].set(xlabel='time (ms)', ylabel='lapping force W_d (N)',
                   title=f'force: peak {run.peak_force:.0f} N, RMS {run.rms_force:.0f} N')
    for ax in axes.flat:
        ax.ticklabel_format(useOffset=False)
    if title:
        fig.suptitle(title)
    return _save(fig, path)


def draw_phase_portrait(ax, x: np.ndarray, rate: np.ndarray) -> None:
    """x' against x as a density: each bin coloured by the samples in it on a log scale
    (dark: many; empty bins left white), so where a chaotic trajectory folds and crosses
    itself a hundred thousand times its structure shows, instead of a solid patch of lines."""
    from matplotlib.colors import LogNorm

    x, rate = np.asarray(x, float), np.asarray(rate, float)
    keep = np.isfinite(x) & np.isfinite(rate)
    x, rate = x[keep], rate[keep]
    if x.size < 2 or np.ptp(x) == 0 or np.ptp(rate) == 0:
        ax.plot(x, rate, '.', ms=2, color='tab:blue')   # a point or a line: nothing to bin
        return
    # the path in light grey underneath joins the bins a fast stretch of orbit skips
    ax.plot(x, rate, lw=0.2, color='0.8', zorder=0, rasterized=True)
    bins = int(np.clip(np.sqrt(x.size), 50, PHASE_BINS))
    counts, x_edges, rate_edges = np.histogram2d(x, rate, bins=bins)
    image = ax.pcolormesh(x_edges, rate_edges, np.ma.masked_equal(counts.T, 0),
                          norm=LogNorm(vmin=1, vmax=max(counts.max(), 2)), cmap='viridis_r',
                          shading='flat', rasterized=True)
    ax.figure.colorbar(image, ax=ax, pad=0.01, label='samples per bin')


def _at_least(ax, xs, ys, span: float) -> None:
    """Keep a point-like Poincare map from being blown up to round-off scale."""
    if len(xs):
        for values, setter in ((xs, ax.set_xlim), (ys, ax.set_ylim)):
            middle = (values.max() + values.min()) / 2
            half = max(np.ptp(values) / 2 * 1.1, span / 2)
            setter(middle - half, middle + half)


def plot_segment(s, index: int, directory: str | Path) -> Path:
    """A segment's figure (analyse.Segment, with its bounded sample): phase portrait, Poincare
    map, the last 5 ms of force and the force spectrum, all from the segment's newest data."""
    from scipy.signal import welch

    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    x, rate, force = s.sample.x.values(), s.sample.rate.values(), s.sample.force.values()
    px, pv = s.sample.strobe_x.values(), s.sample.strobe_x_dot.values()
    regime = s.final.regime_name if s.final else 'no verdict'
    fig, ax = plt.subplots(1, 4, figsize=(17, 3.6))
    if x.size:
        draw_phase_portrait(ax[0], x, rate)
        for edge in (-1, 1):
            ax[0].axvline(edge, color='grey', lw=0.8, ls='--')
    ax[0].set(xlabel='x = delta / b', ylabel='d delta / dt (m/s)',
              title=f'phase portrait, {regime}')
    ax[1].plot(px, pv, '.', ms=2, color='tab:red')
    _at_least(ax[1], px, pv, span=0.1)
    ax[1].set(xlabel='x at strobe', ylabel="x' at strobe",
              title=f'Poincare map ({px.size} strobes)')
    window = force[-int(FORCE_WINDOW_SECONDS / s.sample_period):] if force.size else force
    ax[2].plot(1e3 * s.sample_period * np.arange(window.size), window, lw=0.6,
               color='tab:green')
    ax[2].set(xlabel='time in the last 5 ms (ms)', ylabel='lapping force (N)',
              title='force history')
    if force.size > 256:
        freq, psd = welch(force - force.mean(), fs=1 / s.sample_period, nperseg=4096)
        ax[3].semilogy(freq / 1e3, psd + 1e-300, lw=0.7)
    ax[3].set(xlabel='frequency (kHz)', ylabel='PSD (N^2/Hz)',
              title=f'force spectrum, last {force.size * s.sample_period:.3g} s')
    for a in ax[:3]:
        a.ticklabel_format(useOffset=False)
    fig.suptitle(f'T_a = {s.amplitude:g} N m, t = {s.start:.2f} to {s.end:.2f} s')
    fig.tight_layout()
    path = directory / f'segment_{index:02d}_Ta_{s.amplitude:g}.png'
    fig.savefig(path, dpi=100)
    _discard(fig)
    return path


def _discard(fig) -> None:
    """Close a figure and free it now: a closed figure lives on in reference cycles, its
    renderer's buffers (hundreds of MB for a dense line) with it, until the cycle collector
    runs, so figures drawn one after another would pile up."""
    plt.close(fig)
    gc.collect()


def plot_timeline(timeline, directory: str | Path) -> Path:
    """The whole bag (analyse.Timeline): regime against ultrasonic amplitude, and the force's
    min and max per interval (one interval per verdict or chunk until there are too many,
    then each spans more, so every peak stays visible)."""
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    fig, (ax, bottom) = plt.subplots(2, 1, figsize=(12, 6.4), sharex=True,
                                     gridspec_kw={'height_ratios': [3, 2]})
    times, low, high = timeline.regime.arrays()
    _envelope(ax, times, low, high, 'tab:purple')
    ax.set_yticks(range(6), ['insufficient', 'no separation', 'periodic impacts', 'quasi-periodic',
                             'chaotic', 'transient'])
    twin = ax.twinx()
    _envelope(twin, *timeline.amplitude.arrays(), 'tab:orange')
    twin.set_ylabel('T_a (N m)', color='tab:orange')
    ax.set_title('regime timeline against ultrasonic amplitude')
    _envelope(bottom, *timeline.force.arrays(), 'tab:green')
    per = timeline.force.blocks_per_interval
    bottom.set(xlabel='simulated time (s)', ylabel='lapping force (N)',
               title=f'force, min and max per {per} chunk{"s" if per > 1 else ""}')
    fig.tight_layout()
    path = directory / 'regime_timeline.png'
    fig.savefig(path, dpi=100)
    _discard(fig)
    return path


def _envelope(ax, times, low, high, colour: str) -> None:
    """Steps through each interval's max and min, the band between them filled."""
    ax.step(times, high, where='post', color=colour)
    if np.any(low != high):
        ax.step(times, low, where='post', color=colour, lw=0.6)
        ax.fill_between(times, low, high, step='post', color=colour, alpha=0.3, lw=0)


REGIME_COLOURS = ['lightgrey', 'tab:blue', 'tab:green', 'tab:olive', 'tab:red', 'khaki']
REGIME_LABELS = ['insufficient', 'no separation', 'periodic impacts', 'quasi-periodic', 'chaotic',
                 'transient']


def plot_sweep(points: Sequence, path: str | Path, title: str = '') -> Path:
    """Bifurcation diagram (strobe x against T_a), Lyapunov exponents and the regime strip."""
    fig, (top, middle, strip) = plt.subplots(3, 1, figsize=(12, 9), sharex=True,
                                             gridspec_kw={'height_ratios': [3, 2, 0.6]})
    for direction, colour in (('up', 'tab:blue'), ('down', 'tab:orange')):
        branch = [p for p in points if p.direction == direction]
        for p in branch:
            top.plot(np.full(p.strobe_x.size, p.amplitude), p.strobe_x, '.', ms=1.5, color=colour,
                     alpha=0.5)
        middle.plot([p.amplitude for p in branch], [p.tangent_lyapunov for p in branch], '-',
                    color=colour, label=f'tangent dynamics, sweep {direction}')
        middle.plot([p.amplitude for p in branch], [p.data_lyapunov for p in branch], '.',
                    color=colour, label=f'from data, sweep {direction}')
        row = 0 if direction == 'up' else 1
        for p in branch:
            strip.add_patch(plt.Rectangle((p.amplitude - 0.5 * _spacing(points), row),
                                          _spacing(points), 1, color=REGIME_COLOURS[p.regime]))
    top.set(ylabel='x at strobe', title=title or 'bifurcation diagram (one mesh cycle strobe)')
    for edge in (-1, 1):
        top.axhline(edge, color='grey', lw=0.6, ls='--')
    middle.axhline(0, color='black', lw=0.6)
    middle.set(ylabel='largest Lyapunov exponent (1/s)')
    middle.legend(fontsize=8)
    strip.set(ylim=(0, 2), yticks=[0.5, 1.5], yticklabels=['up', 'down'], xlabel='T_a (N m)')
    strip.legend(handles=[plt.Rectangle((0, 0), 1, 1, color=c) for c in REGIME_COLOURS],
                 labels=REGIME_LABELS,
                 ncol=6, fontsize=8, loc='upper center', bbox_to_anchor=(0.5, -0.9))
    return _save(fig, path)


def plot_map(rows: Sequence[dict], study, line: Sequence[tuple], path: str | Path,
             title: str = '') -> Path:
    """Regimes as colours over the two axes (one panel per direction), peak force contours,
    the zero contour of the tangent Lyapunov exponent, the operating line, the preset's point."""
    from matplotlib.colors import BoundaryNorm, ListedColormap

    xs, ys = np.asarray(study.x.values, float), np.asarray(study.y.values, float)
    fig, axes = plt.subplots(1, len(study.directions), figsize=(9 * len(study.directions), 6.5),
                             squeeze=False)
    cmap = ListedColormap(REGIME_COLOURS)
    norm = BoundaryNorm(np.arange(len(REGIME_COLOURS) + 1) - 0.5, len(REGIME_COLOURS))
    for ax, direction in zip(axes[0], study.directions):
        grids = {name: np.full((ys.size, xs.size), np.nan)
                 for name in ('regime_code', 'peak_force', 'tangent_lyapunov')}
        for r in rows:
            if r['direction'] == direction:
                for name, grid in grids.items():
                    grid[int(r['y_index']), int(r['x_index'])] = float(r[name] or 'nan')
        ax.pcolormesh(_edges(xs), _edges(ys), grids['regime_code'], cmap=cmap, norm=norm)
        if xs.size > 1 and ys.size > 1:
            force = ax.contour(xs, ys, grids['peak_force'], levels=6, colors='black',
                               linewidths=0.6)
            ax.clabel(force, fmt='%.0f N', fontsize=7)
            lyap = grids['tangent_lyapunov']
            if np.nanmin(lyap) < 0 < np.nanmax(lyap):
                ax.contour(xs, ys, lyap, levels=[0.0], colors='white', linewidths=1.2,
                           linestyles='--')
        line_x = np.array([x for _, x in line], float)
        ax.plot(line_x, ys, 'o-', color='black', mfc='white', ms=4, lw=1.5,
                label='operating line')
        base = study.params.as_dict()
        ax.plot(base[study.x.name], base[study.y.name], '*', color='gold', mec='black', ms=16,
                label='the preset\'s point')
        ax.set(xlabel=study.x.label(), ylabel=study.y.label(),
               title=f'continued {direction}ward along {study.x.name}')
    marks, names = axes[0, 0].get_legend_handles_labels()
    fig.legend(handles=[plt.Rectangle((0, 0), 1, 1, color=c) for c in REGIME_COLOURS] + marks,
               labels=REGIME_LABELS + names, ncol=4, fontsize=9, loc='lower center')
    fig.suptitle((title + '\n' if title else '')
                 + 'regimes (colour), peak force (black contours, N), '
                 'tangent Lyapunov exponent = 0 (white dashes),\noperating line: for each y the '
                 'largest x with periodic impacts below the first point beyond the onset of chaos',
                 fontsize=10)
    fig.tight_layout(rect=(0, 0.1, 1, 1))
    return _save(fig, path, tight=False)


def _edges(centres: np.ndarray) -> np.ndarray:
    """Cell edges around grid centres (half a step beyond the ends; width 1 for one value)."""
    if centres.size == 1:
        return np.array([centres[0] - 0.5, centres[0] + 0.5])
    middle = (centres[1:] + centres[:-1]) / 2
    return np.concatenate(([2 * centres[0] - middle[0]], middle, [2 * centres[-1] - middle[-1]]))


def _spacing(points: Sequence) -> float:
    amplitudes = sorted({p.amplitude for p in points})
    return min(np.diff(amplitudes)) if len(amplitudes) > 1 else 1.0


def _save(fig, path: str | Path, dpi: int = 110, tight: bool = True) -> Path:
    if tight:
        fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return path
