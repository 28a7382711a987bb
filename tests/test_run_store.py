"""The run-time store (pfplan/run_store.py) and the run-time memos it keeps (pfplan/run_operators.py,
pfplan/on_demand/rotation_slices.py); the stepped identification labelled a fraction at a time
(pfplan/identification.py).

A plan read from the store is the one the same re-plan makes (distinct forbidden sets kept apart, a
``NoPlanError`` kept as one); a slice absorbed into another slice set, whose hypotheses are numbered
otherwise, gives the same labels by name as the slice built there; a corrupt store is ignored; the specs
memo of the re-plans gives the specs computed afresh and tells directions apart; the stepped identification
asks the same poses in the same order and labels none past the fraction where it finds a state.
"""

from __future__ import annotations

import numpy as np
import pytest

from pfplan.errors import NoPlanError


def _ops_equal(a, b) -> bool:
    return (set(a.central) == set(b.central)
            and all(np.array_equal(a.central[s], b.central[s]) for s in a.central)
            and all(np.array_equal(a.masks[s], b.masks[s]) for s in a.masks) and set(a.masks) == set(b.masks)
            and all(a.specs[s] == b.specs[s] for s in a.specs))


@pytest.fixture
def replanned(reduced_cube_plan):
    """The reduced cube's operators with three run-time plans kept: from a non-goal state of the plan, the same
    with its own set forbidden, and one with every direction forbidden there (no plan)."""
    from pfplan.run_operators import Operators

    an, sol = reduced_cube_plan
    ops = Operators.from_solution(an, sol)
    name = next(s for s in sol.operators if len(sol.operators[s].mask) and sol.operators[s].mask.any())
    own = {name: sol.operators[name].mask.copy()}
    every = {name: np.ones(len(an.partition.dirs), bool)}
    first = ops.plan_memo.operators(an, name)
    second = ops.plan_memo.operators(an, name, own)
    with pytest.raises(NoPlanError):
        ops.plan_memo.operators(an, name, every)
    return an, sol, ops, name, (None, own, every), (first, second)


def test_a_plan_read_from_the_store_is_the_one_the_replan_makes(replanned, tmp_path, monkeypatch):
    import pfplan.run_operators as run_operators
    from pfplan import run_store
    from pfplan.run_operators import Operators

    an, sol, ops, name, (none, own, every), (first, second) = replanned
    path = tmp_path / "store.pickle"
    assert run_store.save(an, ops, path).status == "written"
    assert run_store.save(an, ops, path).status == "unchanged"
    fresh = Operators.from_solution(an, sol)

    def no_planning(*a, **k):
        raise AssertionError("planned: the store's plan was not used")

    monkeypatch.setattr(run_operators, "solve", no_planning)
    note = run_store.load(an, fresh, path)
    assert note.status == "read" and note.replans == 3
    assert _ops_equal(fresh.plan_memo.operators(an, name), first)
    assert _ops_equal(fresh.plan_memo.operators(an, name, own), second)
    assert not _ops_equal(first, second)  # the two forbidden sets are two plans, kept apart
    with pytest.raises(NoPlanError):
        fresh.plan_memo.operators(an, name, every)


def test_a_corrupt_store_is_ignored(replanned, tmp_path):
    from pfplan import run_store
    from pfplan.run_operators import Operators

    an, sol, ops, *_ = replanned
    path = tmp_path / "store.pickle"
    run_store.save(an, ops, path)
    data = path.read_bytes()
    path.write_bytes(data[:-10] + b"0123456789")
    fresh = Operators.from_solution(an, sol)
    note = run_store.load(an, fresh, path)
    assert note.status.startswith("ignored") and len(fresh.plan_memo) == 0


def test_the_specs_memo_gives_the_specs_made_afresh_and_tells_directions_apart(reduced_cube_plan):
    from pfplan.run_operators import Operators
    from pfplan.solution import Operator

    an, sol = reduced_cube_plan
    memo: dict = {}
    plain = Operators.from_solution(an, sol)
    kept = Operators.from_solution(an, sol, memo)
    assert _ops_equal(plain, kept) and len(memo) == len(sol.operators)
    name, op = next((s, o) for s, o in sol.operators.items() if abs(o.central).max() < 0.999)
    turned = -op.central  # another direction for the same state
    other = type(sol)(**{**sol.__dict__, "operators": {**sol.operators, name: Operator(op.mask, turned, op.margin)}})
    again = Operators.from_solution(an, other, memo)
    assert again.specs[name] == Operators.from_solution(an, other).specs[name]
    assert again.specs[name] != kept.specs[name]


def test_a_slice_absorbed_elsewhere_labels_as_the_slice_built_there(reduced_cube_plan):
    """Slices built in one order in one set and absorbed into another that numbered a different slice's
    hypotheses first: the labels of boxes about those rotations name the same contacts."""
    from pfplan.fcl_scene import Scene
    from pfplan.on_demand.rotation_slices import RotationSlices
    from pfplan.partition_build import measurement_grid

    an, _ = reduced_cube_plan
    task = an.task
    origin, cell, _ = measurement_grid(task, 1.0)
    polys = Scene.from_task(task).polytopes
    base = RotationSlices(task, polys, origin, cell)
    k0 = np.round(-base.theta0 / base.delta).astype(int)  # the slice of zero turn
    a, b = (RotationSlices(task, polys, origin, cell) for _ in range(2))
    ks = [tuple(int(v) for v in k0 + d) for d in ((0, 0, 0), (1, 0, 0), (0, 1, -1))]
    for k in ks:
        a.slice(k)
    b.slice(tuple(int(v) for v in k0 + (-1, -1, 1)))  # numbers other hypotheses first
    built = b.slices_built
    for k in ks:
        b.absorb(k, a.export(k))
    assert b.slices_built == built  # absorbed, not built
    assert a.keys != b.keys  # numbered otherwise: the labels are compared by name
    rng = np.random.default_rng(5)
    Q = np.zeros((300, 6))
    ws = np.asarray(task.workspace, dtype=float)[base.t]
    Q[:, base.t] = rng.uniform(ws[:, 0], ws[:, 1], (300, 3))
    Q[:, base.r] = np.stack([a.rotation(ks[i]) for i in rng.integers(0, len(ks), 300)])
    la, lb = a.labels(Q), b.labels(Q)
    names_a = [{a.keys[h] for h in np.flatnonzero(row)} for row in la]
    names_b = [{b.keys[h] for h in np.flatnonzero(row)} for row in lb]
    assert names_a == names_b
    assert sum(bool(n) for n in names_a) >= 20  # the boxes meet contacts


def test_the_stepped_identification_labels_one_fraction_at_a_time(reduced_cube_plan, monkeypatch):
    """A state found at the second fraction's third pose: the poses asked are _stepped's, in its order, up to
    that one; the labels computed are those of the first two fractions' poses only."""
    import pfplan.identification as identification

    an, _ = reduced_cube_plan
    U = an.cs.U
    q_hat = np.asarray(an.task.start.configuration, dtype=float)
    dofs = [3, 4, 5]
    every = list(identification._stepped(q_hat, U, identification.TURN_COMPLIANCE, dofs))
    target = every[2 * len(dofs) + 2]
    asked, labelled = [], []
    found = an.partition.states[0]
    monkeypatch.setattr(type(an.partition.cs), "keep_labels", lambda cs, Q: labelled.extend(np.atleast_2d(Q)))
    monkeypatch.setattr(an.space, "classify",
                        lambda q, f: asked.append(np.array(q)) or (found if np.array_equal(q, target) else None))
    s = identification._classify_stepped(an, q_hat, np.ones(6), U, identification.TURN_COMPLIANCE, dofs)
    assert s is found
    assert len(asked) == 2 * len(dofs) + 3 and all(np.array_equal(x, y) for x, y in zip(asked, every))
    assert len(labelled) == 2 * 2 * len(dofs)
    assert all(np.array_equal(x, y) for x, y in zip(labelled, every))


def test_a_campaign_writes_its_replans_and_the_next_one_reads_them(replanned, tmp_path, monkeypatch):
    """``Campaign.open`` / ``close`` as ``pfplan simulate`` uses them: the first campaign finds no store and writes its
    run-time plans at the cache's path; the next reads them back."""
    from pfplan import run_store
    from pfplan.run_operators import Operators

    an, sol, ops, *_ = replanned
    monkeypatch.setattr(run_store, "store_path", lambda an, resolution=None: tmp_path / "campaign.pickle")
    first, note = run_store.Campaign.open(an, Operators.from_solution(an, sol))
    assert note.status == "none"
    first.ops = ops  # the campaign's trials made these run-time plans
    assert first.close().status == "written" and (tmp_path / "campaign.pickle").exists()
    fresh = Operators.from_solution(an, sol)
    _, note = run_store.Campaign.open(an, fresh)
    assert note.status == "read" and note.replans == 3 and len(fresh.plan_memo) == 3


def test_a_compare_campaign_adds_what_its_trials_learn_to_the_store(reduced_cube_plan, tmp_path, monkeypatch):
    """``pfplan compare``'s campaign carries its store into the worker processes (the store's analysis and
    operators are the campaign's own after unpickling, so a worker's re-plans reach it); a trial that re-plans
    writes the store, one that learns nothing reads and writes nothing, and a later campaign reads the plan."""
    import pickle

    pytest.importorskip("pydrake")
    import models.runner
    from models.parallel import Campaign, run_trial_of
    from pfplan import run_store
    from pfplan.run_operators import Operators

    an, sol = reduced_cube_plan
    name = next(s for s in sol.operators if len(sol.operators[s].mask) and sol.operators[s].mask.any())
    monkeypatch.setattr(run_store, "store_path", lambda an, resolution=None: tmp_path / "store.pickle")

    def replanning(an, ops, mode, draw):  # a trial whose executor re-plans from `name` once
        ops.plan_memo.operators(an, name)
        return {"trial": draw.index}, None

    monkeypatch.setattr(models.runner, "run_one", replanning)
    store, note = run_store.Campaign.open(an, Operators.from_solution(an, sol))
    assert note.status == "none"
    worker = pickle.loads(pickle.dumps(Campaign(an, store.ops, 1, 0.0, store)))  # as a worker process gets it
    assert worker.store.ops is worker.ops and worker.store.an is worker.an
    run_trial_of(worker, "damping", 0)
    assert (tmp_path / "store.pickle").exists()
    assert worker.store.keep() is None  # nothing new since the trial's write
    later, note = run_store.Campaign.open(an, Operators.from_solution(an, sol))
    assert note.status == "read" and note.replans == 1 and len(later.ops.plan_memo) == 1


def test_the_turn_guards_range_is_read_from_the_store_not_built_again(replanned, tmp_path, monkeypatch):
    """The six-dof turn range a campaign computed is written with its store; a process that has none reads it
    back and the turn guard takes it without building its bisection's slices."""
    import pfplan.six_dof_turns as six_dof_turns
    from pfplan import run_store
    from pfplan.run_operators import Operators

    an, sol, ops, *_ = replanned
    monkeypatch.setattr(six_dof_turns, "_RANGES", {})  # a fresh process
    found = six_dof_turns.six_dof_turn_range(an)
    path = tmp_path / "store.pickle"
    assert run_store.save(an, ops, path).status == "written"
    monkeypatch.setattr(six_dof_turns, "_RANGES", {})  # another process

    def no_bisection(an):
        raise AssertionError("built the turn range again: the store's was not used")

    monkeypatch.setattr(six_dof_turns, "slice_turn_range", no_bisection)
    assert run_store.load(an, Operators.from_solution(an, sol), path).status == "read"
    kept = six_dof_turns.six_dof_turn_range(an)
    assert all(np.array_equal(a, b) for a, b in zip(kept, found))
