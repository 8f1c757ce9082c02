"""kernel_ab's variants: a revision's core package with a diff applied, imported beside
the tree's (the benchmark itself is timed by hand, never asserted)."""

import difflib
import re
import subprocess
from pathlib import Path

import pytest

from lapping_sim.core.kernel_ab import CORE, exact_at

REPO = Path(__file__).resolve().parents[2]
EXACT = CORE + '/exact.py'


def head_exact() -> str:
    return subprocess.run(['git', '-C', str(REPO), 'show', f'HEAD:{EXACT}'], check=True,
                          capture_output=True, text=True).stdout


def diff_of(old: str, new: str) -> str:
    return ''.join(difflib.unified_diff(old.splitlines(keepends=True),
                                        new.splitlines(keepends=True),
                                        f'a/{EXACT}', f'b/{EXACT}'))


def test_a_patch_is_applied_to_the_revision_before_it_is_imported(tmp_path):
    source = head_exact()
    depth = int(re.search(r'^MAX_DEPTH = (\d+)', source, re.MULTILINE).group(1))
    patch = tmp_path / 'deeper.patch'
    patch.write_text('A variant: one halving more.\n\n' + diff_of(
        source, source.replace(f'MAX_DEPTH = {depth}', f'MAX_DEPTH = {depth + 1}', 1)))
    plain, _ = exact_at('HEAD', tmp_path / 'a', 'lapping_sim.core._test_plain')
    varied, varied_rig = exact_at('HEAD', tmp_path / 'b', 'lapping_sim.core._test_varied', patch)
    assert plain.MAX_DEPTH == depth
    assert varied.MAX_DEPTH == depth + 1
    assert varied_rig.__name__ == 'lapping_sim.core._test_varied.rig'


def test_a_patch_that_does_not_apply_is_refused_naming_it_and_the_revision(tmp_path):
    source = head_exact()
    patch = tmp_path / 'stale.patch'
    patch.write_text(diff_of(source.replace('MAX_DEPTH = ', 'MAX_DEPTH_OLD = '), source))
    with pytest.raises(SystemExit, match=r'--patch .*stale\.patch does not apply to HEAD'):
        exact_at('HEAD', tmp_path / 'a', 'lapping_sim.core._test_stale', patch)


def test_an_unknown_revision_is_refused_naming_it(tmp_path):
    with pytest.raises(SystemExit, match=r"no revision 'no-such-revision'"):
        exact_at('no-such-revision', tmp_path / 'a', 'lapping_sim.core._test_unknown')
