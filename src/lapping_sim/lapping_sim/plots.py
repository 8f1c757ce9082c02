"""Figures a person would rather look at than read (matplotlib, no display needed)."""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import matplotlib
import numpy as np

matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402

# Force histories show this much of the end of a run: a few mesh cycles.
FORCE_WINDOW_SECONDS = 0.005


def plot_runs(runs: Sequence, path: str | Path, title: str = '') -> Path:
    """One row per run: phase portrait, Poincare map, force history."""
    fig, axes = plt.subplots(len(runs), 3, figsize=(13, 3.4 * len(runs)), squeeze=False)
    for row, run in zip(axes, runs):
        a = run.arrays
        contact = 'no separation' if run.contact == 'none' else f'{run.contact} impacts'
        label = f'T_a = {run.amplitude:g} N m, {contact}'
        row[0].plot(a['x'], a['x_dot'], lw=0.15, color='tab:blue')
        for edge in (-1, 1):
            row[0].axvline(edge, color='grey', lw=0.8, ls='--')
        row[0].set(xlabel='x = delta / b', ylabel="x' (d x / d tau)", title=f'phase portrait, {label}')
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
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _at_least(ax, xs, ys, span: float) -> None:
    """Keep a point-like Poincare map from being blown up to round-off scale."""
    if len(xs):
        for values, setter in ((xs, ax.set_xlim), (ys, ax.set_ylim)):
            middle, half = (values.max() + values.min()) / 2, max(np.ptp(values) / 2 * 1.1, span / 2)
            setter(middle - half, middle + half)
