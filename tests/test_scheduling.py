"""The test session's own scheduling under pytest-xdist (conftest.one_group_ahead_scheduling): a
worker takes its next group only when it is down to its last test, so the groups left go to
whichever worker gets there first."""

from types import SimpleNamespace

from conftest import one_group_ahead_scheduling


class Worker:
    """What the scheduler sees of an xdist worker: it is sent test indices and may be shut down."""

    def __init__(self, name):
        self.gateway = SimpleNamespace(id=name)
        self.shutting_down = False
        self.sent: list[int] = []

    def send_runtest_some(self, indices):
        self.sent += list(indices)

    def shutdown(self):
        self.shutting_down = True


# group "many": 3 short tests; then three groups of one long test each
TESTS = [("t.py::a", "many"), ("t.py::b", "many"), ("t.py::c", "many"),
         ("u.py::long1", "g1"), ("u.py::long2", "g2"), ("u.py::long3", "g3")]


def _scheduler(cls, tests=TESTS):
    """Two workers that collected `tests` (nodeid, group), scheduled in their order."""
    config = SimpleNamespace(getvalue={"tx": ["2*popen"]}.__getitem__, option=SimpleNamespace(loadscopereorder=False))
    sched = cls(config)
    workers = [Worker("gw0"), Worker("gw1")]
    for w in workers:
        sched.add_node(w)
        sched.add_node_collection(w, [t for t, _ in tests], [g for _, g in tests])
    sched.schedule()
    return sched, workers


def test_a_worker_takes_a_new_group_only_at_its_last_test():
    sched, (w0, w1) = _scheduler(one_group_ahead_scheduling())
    # the first group to one worker, the second to the other, which needs a next test: a third group
    assert w0.sent == [0, 1, 2] and w1.sent == [3, 4]
    sched.mark_test_complete(w0, 0)  # w0 still holds two tests: nothing more (xdist's own rule would give it g3)
    assert w0.sent == [0, 1, 2]
    sched.mark_test_complete(w1, 3)  # w1 holds its last test: it takes the last group
    assert w1.sent == [3, 4, 5] and w0.sent == [0, 1, 2]
    sched.mark_test_complete(w0, 1)  # no group left: w0 is told to stop after its tests
    assert w0.shutting_down and not w1.shutting_down


def test_xdist_s_own_rule_would_have_queued_the_last_group_behind_a_busy_worker():
    # (the check above can fail: the plain loadgroup scheduler gives w0 the last group at once)
    from xdist.scheduler import LoadGroupScheduling

    sched, (w0, _) = _scheduler(LoadGroupScheduling)
    sched.mark_test_complete(w0, 0)
    assert w0.sent == [0, 1, 2, 5]
