"""Running load statistics equal numpy's over the whole record, across chunk boundaries."""
import numpy as np

from vload_ros.core.stats import RunningLoadStats


def test_chunked_statistics_equal_whole_record():
    rng = np.random.default_rng(0)
    f = 5000.0 + 800.0 * rng.standard_normal(10_000)
    f[f < 3000] = 0.0                       # some lift-offs
    stats = RunningLoadStats(1, shift=[5000.0])
    for part in np.array_split(f, 17):
        stats.add(0, part)
    s = stats.summary(0)
    assert s.samples == f.size
    np.testing.assert_allclose([s.mean, s.std], [f.mean(), f.std()], rtol=1e-12)
    assert s.dlc == s.std / s.mean and s.minimum == 0.0 and s.maximum == f.max()
    contact = f > 0
    assert s.lift_offs == np.count_nonzero(contact[:-1] & ~contact[1:])
    assert s.lift_offs > 10


def test_lift_off_across_windows_counted_once():
    stats = RunningLoadStats(2)
    stats.add(1, [10.0, 0.0])
    assert stats.summary(1).lift_offs == 1
    stats.reset()
    stats.add(1, [0.0, 0.0, 5.0, 0.0])       # still airborne, lands, lifts again
    assert stats.summary(1).lift_offs == 1
    assert np.isnan(stats.summary(0).mean) and stats.summary(0).samples == 0


def test_a_tyre_in_the_air_at_its_first_sample_has_not_lifted_off():
    stats = RunningLoadStats(2)
    stats.add(0, [0.0, 0.0, 4.0, 0.0])       # starts in the air, lands, lifts off once
    stats.add(1, [0.0])
    stats.add(1, [3.0, 0.0])                 # chunk by chunk: the first sample counts once only
    assert [stats.summary(i).lift_offs for i in range(2)] == [1, 1]
    stats.grow(3)
    stats.add(2, [0.0, 1.0])                 # a new tyre starts unseen, too
    assert stats.summary(2).lift_offs == 0


def test_grow_keeps_contact_state():
    stats = RunningLoadStats(1)
    stats.add(0, [1.0, 0.0])
    stats.grow(3)
    stats.add(0, [0.0, 2.0, 0.0])
    stats.add(2, [3.0, 0.0])
    assert [stats.summary(i).lift_offs for i in range(3)] == [1, 0, 1]
