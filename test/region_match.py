"""Comparing live slip regions with the offline model's, shared by the online and ROS tests."""

# Offline regions whose peak Q_i stays this close to 1 may go either way online
# (the sliding-window spline differs slightly from the whole-log one): only
# clear slips must be found; every live region must still be an offline one.
CLEAR_MARGIN = 0.02


def assert_regions_match(live, offline, tolerance):
    """Clear offline regions each have a live one starting within tolerance [s], and vice versa for all live."""
    def near(region, others):
        return any(o.contact == region.contact and abs(o.start - region.start) <= tolerance for o in others)

    clear = [r for r in offline if r.peak_quality >= 1.0 + CLEAR_MARGIN]
    assert clear, 'the log has no clear slip to compare'
    missed = [r for r in clear if not near(r, live)]
    extra = [r for r in live if not near(r, offline)]
    assert not missed, f'offline regions the live monitor missed: {missed}'
    assert not extra, f'live regions the offline model does not have: {extra}'
