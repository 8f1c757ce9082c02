"""Nothing escapes the tiers: every collected test has exactly one of unit, ros and bench."""

from tiers import COLLECTED, TIERS


def test_every_test_has_exactly_one_tier(request):
    tiers = {item.nodeid: [name for name in TIERS if item.get_closest_marker(name)]
             for item in request.config.stash[COLLECTED]}
    wrong = {nodeid: found for nodeid, found in tiers.items() if len(found) != 1}
    assert not wrong, f'tests without exactly one of {TIERS}: {wrong}'
