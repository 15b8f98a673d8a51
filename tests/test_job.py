"""The drilling job's pieces against independent truths: compensation against an equilibrium solved
here on the URDF's own FK (finite differences, scipy), ruckig move times against closed-form
trapezoids, the ladder and the order against brute force over every order and every choice."""

import itertools

import numpy as np
import pytest
from scipy.optimize import fsolve

import oracle
import stiffpose as sp
from conftest import ROOT
from stiffpose.job.compensate import compensate
from stiffpose.job.ladder import shortest_path
from stiffpose.job.order import tsp_order
from stiffpose.job.sequence import hole_candidates, sequence
from stiffpose.job.timing import MotionLimits, limits_of, move_time


def _loaded_tcp(q, w, k):
    """Loaded TCP position by the URDF oracle: solve k δθ = J_fd(q + δθ)ᵀ w, then FK(q + δθ)."""
    f = lambda d: k * d - oracle.jacobian_fd(q + d).T @ w
    d = fsolve(f, np.zeros(6), xtol=1e-12)
    return oracle.tcp_pose(q + d)[:3, 3]


@pytest.mark.parametrize("q", [[0.1, 0.3, -0.2, 0.0, -1.1, 0.4], [-0.6, 0.5, -0.4, 0.3, -0.9, 1.0]])
def test_compensated_posture_lands_on_the_hole_under_load(q):
    r = sp.load_robot("fanuc_m10ia")
    w = np.array([20.0, -10.0, 250.0, 0.0, 0.0, 3.0])
    c = compensate(r, q, w)
    target = oracle.tcp_pose(np.asarray(q))[:3, 3]
    before = np.linalg.norm(_loaded_tcp(np.asarray(q), w, r.stiffness) - target)
    after = np.linalg.norm(_loaded_tcp(c.q_command, w, r.stiffness) - target)
    assert c.converged and before > 2e-5
    assert after < 1e-6 + 1e-7                   # 1 µm, plus the oracle's finite-difference error
    assert c.error_before == pytest.approx(before, rel=1e-3)


def test_compensation_says_when_it_did_not_converge():
    r = sp.load_robot("fanuc_m10ia")
    c = compensate(r, [0.1, 0.3, -0.2, 0.0, -1.1, 0.4], [0, 0, 250.0, 0, 0, 3.0], max_iter=0)
    assert not c.converged and c.error_after == c.error_before


def _trapezoid(d, v, a):
    """Rest-to-rest time with velocity v and acceleration a (infinite jerk): closed form."""
    return d / v + v / a if d >= v * v / a else 2 * np.sqrt(d / a)


@pytest.mark.parametrize("d, v, a", [(2.0, 1.0, 1.0), (0.3, 1.0, 1.0), (1.5, 3.0, 10.0), (0.01, 3.67, 14.7)])
def test_move_time_is_the_time_optimal_profile(d, v, a):
    lim = MotionLimits([v], [a], [1e9])
    assert move_time(lim, [0.0], [d]) == pytest.approx(_trapezoid(d, v, a), rel=1e-6)


def test_joints_are_synchronised_to_the_slowest():
    lim = MotionLimits([1.0, 2.0], [1.0, 5.0], [1e9, 1e9])
    t = move_time(lim, [0.0, 0.0], [2.0, 0.1])
    assert t == pytest.approx(max(_trapezoid(2.0, 1.0, 1.0), _trapezoid(0.1, 2.0, 5.0)), rel=1e-6)


def test_limits_come_from_the_robot():
    r = sp.load_robot("fanuc_m10ia")
    lim = limits_of(r, ramp_s=0.5, jerk_s=0.1, speed=0.5)
    np.testing.assert_allclose(lim.velocity, 0.5 * r.velocity)
    np.testing.assert_allclose(lim.acceleration, r.velocity)
    np.testing.assert_allclose(lim.jerk, 10 * r.velocity)


def test_ladder_equals_brute_force():
    g = np.random.default_rng(4)
    K = [3, 4, 2, 5]
    start = g.uniform(0, 3, K[0])
    end = g.uniform(0, 3, K[-1])
    edges = [g.uniform(0, 3, (a, b)) for a, b in zip(K[:-1], K[1:])]
    path, total = shortest_path(start, edges, end)
    best = min(start[c[0]] + sum(E[c[i], c[i + 1]] for i, E in enumerate(edges)) + end[c[-1]]
               for c in itertools.product(*[range(k) for k in K]))
    assert total == pytest.approx(best, rel=1e-12)
    assert start[path[0]] + sum(E[path[i], path[i + 1]] for i, E in enumerate(edges)) + end[path[-1]] == \
        pytest.approx(total, rel=1e-12)


def test_tsp_equals_brute_force():
    g = np.random.default_rng(7)
    P = g.uniform(0, 1, (8, 2))                              # home + 7 holes
    C = np.linalg.norm(P[:, None] - P[None], axis=-1)
    length = lambda o: C[0, o[0]] + sum(C[a, b] for a, b in zip(o[:-1], o[1:])) + C[o[-1], 0]
    best = min(length(o) for o in itertools.permutations(range(1, 8)))
    assert length(tsp_order(C)) == pytest.approx(best, rel=1e-6)


def _ruckig_times(lim, A, B):
    """Move times computed here with ruckig directly (independent of stiffpose.job.timing)."""
    from ruckig import InputParameter, Ruckig, Trajectory
    inp = InputParameter(6)
    inp.max_velocity, inp.max_acceleration, inp.max_jerk = list(lim.velocity), list(lim.acceleration), list(lim.jerk)
    otg, tr = Ruckig(6), Trajectory(6)
    out = np.empty((len(A), len(B)))
    for i, a in enumerate(A):
        for j, b in enumerate(B):
            inp.current_position, inp.target_position = list(a), list(b)
            otg.calculate(inp, tr)
            out[i, j] = tr.duration
    return out


def test_order_and_choice_equal_brute_force_on_five_holes():
    prob = sp.load_problem(ROOT / "problems/drill_posture.toml")
    scene = prob.scenario
    holes = [prob.holes[i] for i in (0, 2, 4, 6, 8)]
    lim = limits_of(scene.robot)
    cands = []
    for h in holes:
        opt = sp.plan_posture(scene, h, baselines=False)
        c = hole_candidates(scene, h, opt, gamma_step_deg=120.0)
        cands.append(c)
        # every candidate within the tolerance (0 %) of the hole's optimum, and verified clear
        assert np.all(c.objective <= opt.objective * (1 + 1e-6))
        assert all(scene.collision().report(q).ok for q in c.q)
    home = np.zeros(6)
    seq = sequence(cands, home, lim)
    Q = [c.q for c in cands]
    H0 = [_ruckig_times(lim, home[None], q)[0] for q in Q]
    H1 = [_ruckig_times(lim, q, home[None])[:, 0] for q in Q]
    P = {(a, b): _ruckig_times(lim, Q[a], Q[b]) for a in range(5) for b in range(5) if a != b}
    best = np.inf
    for order in itertools.permutations(range(5)):
        grids = np.ix_(*[np.arange(len(Q[h])) for h in order])
        total = H0[order[0]][grids[0]] + H1[order[-1]][grids[4]]
        for i in range(4):
            total = total + P[(order[i], order[i + 1])][grids[i], grids[i + 1]]
        best = min(best, float(total.min()))
    assert seq.cycle_time == pytest.approx(best, rel=1e-6)


CELL = ROOT / "scenarios/cells/m10ia_drilling_cell.toml"


def test_sweep_bound_holds_for_every_mesh_vertex():
    """Σ|Δq_j| ρ_j bounds the travel of every vertex of every link mesh (URDF oracle FK, trimesh vertices)
    and of the tool boxes' corners, along densely subdivided random joint segments."""
    import trimesh
    from stiffpose.scenario import load_scenario
    scene = load_scenario(CELL)
    rho = scene.collision().sweep_radii()
    _, meshes = oracle.urdf_model()
    verts = {ln: np.asarray(trimesh.load(str(p)).vertices) for ln, p in meshes.items() if ln != "base_link"}
    tool, _ = oracle.read_cell(CELL)
    corners = np.array(list(itertools.product([-0.5, 0.5], repeat=3)))
    g = np.random.default_rng(11)
    r = scene.robot
    for _ in range(4):
        q0, q1 = g.uniform(r.lower, r.upper) * 0.5, g.uniform(r.lower, r.upper) * 0.5
        s = np.linspace(0, 1, 200)

        def points(q):
            P = oracle.link_poses(q)
            pts = [(P[ln][:3, :3] @ v.T).T + P[ln][:3, 3] for ln, v in verts.items()]
            for _, size, T in tool:
                c = (T[:3, :3] @ (corners * size).T).T + T[:3, 3]
                pts.append((P["tool0"][:3, :3] @ c.T).T + P["tool0"][:3, 3])
            return np.vstack(pts)
        X = np.stack([points(q0 + t * (q1 - q0)) for t in s])
        path = np.linalg.norm(np.diff(X, axis=0), axis=-1).sum(axis=0)        # each vertex's path length
        assert path.max() <= np.abs(q1 - q0) @ rho


def test_a_pair_moves_apart_only_by_the_joints_between_its_bodies():
    """docs: the conservative advancement of a path check (job.motion.check_path) lets a pair's distance
    fall by Σ|Δq_j| ρ_j over the joints between its two bodies only (for an obstacle: the joints up to the
    body).  On the URDF oracle's FK: the path of every vertex of link_2 … link_6 in the frame of
    base_link … link_4 (the self pairs of the cell: two or more apart) along random segments stays within
    that bound, and the scene's joints of each pair (body_joints) are the joints between them."""
    import trimesh
    from stiffpose.scenario import load_scenario
    scene = load_scenario(CELL)
    cs = scene.collision()
    rho = cs.sweep_radii()
    _, meshes = oracle.urdf_model()
    verts = {ln: np.asarray(trimesh.load(str(p)).vertices) for ln, p in meshes.items()}
    index = {f"link_{i}": i for i in range(1, 7)} | {"base_link": 0}
    names = [b.name for b in cs.bodies]
    g = np.random.default_rng(12)
    r = scene.robot
    pairs = [(a, b) for a in index for b in index if index[b] - index[a] >= 2]
    for a, b in pairs:
        between = np.zeros(6, bool)
        between[index[a]:index[b]] = True                            # joints index[a] + 1 … index[b]
        assert np.array_equal(cs.body_joints[names.index(a)] ^ cs.body_joints[names.index(b)], between), (a, b)
    for _ in range(3):
        q0, q1 = g.uniform(r.lower, r.upper) * 0.5, g.uniform(r.lower, r.upper) * 0.5
        P = [oracle.link_poses(q0 + t * (q1 - q0)) for t in np.linspace(0, 1, 200)]
        for a, b in pairs:
            X = np.stack([(np.linalg.inv(p[a]) @ p[b])[:3, :3] @ verts[b].T + (np.linalg.inv(p[a]) @ p[b])[:3, 3:4]
                          for p in P])                                # (200, 3, V): b's vertices in a's frame
            path = np.linalg.norm(np.diff(X, axis=0), axis=1).sum(axis=0)
            bound = (np.abs(q1 - q0) * rho)[index[a]:index[b]].sum()
            assert path.max() <= bound, (a, b)
            assert bound < np.abs(q1 - q0) @ rho or index[a] == 0    # tighter than the whole arm's travel


def test_joint_moves_are_checked_along_the_path():
    from stiffpose.job.motion import check_joint_move
    from stiffpose.scenario import load_scenario
    scene = load_scenario(CELL)
    prob = sp.load_problem(ROOT / "problems/drill_posture.toml")
    a = sp.plan_posture(scene, prob.holes[0], baselines=False)
    f = sp.plan_posture(scene, prob.holes[9], baselines=False)
    blocked = check_joint_move(scene, a.q, f.q)               # plate hole to fixture face, straight in q
    assert not blocked.ok and blocked.pair == ("chuck", "worktable")
    d = oracle.body_obstacle_distances(blocked.blocked, CELL)
    assert min(d.values()) < scene.clearance                 # the oracle agrees the sample collides
    free = check_joint_move(scene, np.zeros(6), a.q)          # home to the first hole
    assert free.ok and free.max_step <= scene.clearance / 2
    for t in np.linspace(0, 1, 25):                           # independent spot checks along the path
        d = oracle.body_obstacle_distances(t * a.q, CELL)
        assert min(d.values()) >= scene.clearance / 2


def test_a_job_on_plate_holes_is_verified_move_by_move():
    from stiffpose.job.plan import Process, plan_job
    from stiffpose.scenario import load_scenario
    scene = load_scenario(CELL)
    prob = sp.load_problem(ROOT / "problems/drill_posture.toml")
    holes = [prob.holes[i] for i in (0, 4, 8)]
    lim = limits_of(scene.robot)
    jp = plan_job(scene, holes, np.zeros(6), lim, process=Process(gamma_step_deg=60.0))
    assert sorted(h.hole.name for h in jp.holes) == sorted(h.name for h in holes)
    assert jp.cycle_time <= jp.baseline["cycle_time_s"] * (1 + 1e-9) and jp.flips == 0
    for h in jp.holes:
        assert h.deflection <= h.optimum * (1 + 1e-6)                  # tolerance 0 (REL_EPS): each hole at its optimum
        assert h.compensated and h.error_after < 1e-6 < h.error_before
        np.testing.assert_allclose(oracle.tcp_pose(h.q, tcp_xyz=(0, 0, 0.22))[:3, 3], h.hole.point, atol=1e-9)
    kinds = [m.kind for m in jp.moves]
    assert kinds.count("feed") == 3 and kinds.count("approach") == 3 and kinds[0] == "joint" and kinds[-1] == "joint"
    for m in jp.moves:                                                 # independent spot checks of every motion
        path = m.q_path
        for q in path[:: max(1, len(path) // 6)]:
            d = oracle.body_obstacle_distances(q, CELL)
            assert min(d.values()) > (0.0 if m.kind in ("feed", "retract") else scene.clearance / 2)
        assert np.all(scene.robot.within_limits(path))
    total = sum(m.duration_s for m in jp.moves)
    assert jp.cycle_time == pytest.approx(total)


def test_closed_form_move_times_equal_ruckig():
    """The batched rest-to-rest times of the order and ladder tables against ruckig called here directly:
    random moves, tiny ones (no cruise, no acceleration limit reached), zero moves, unequal limits."""
    from stiffpose.job.timing import move_times
    g = np.random.default_rng(3)
    for lim in (limits_of(sp.load_robot("fanuc_m10ia")),
                MotionLimits([1.0, 2, 3, 1, 1, 1], [0.5, 1, 10, 2, 3, 4], [100.0, 1, 5, 2e3, 0.3, 7])):
        A = g.uniform(-2, 2, (30, 6))
        B = np.concatenate([g.uniform(-2, 2, (10, 6)), A[:10] + g.normal(0, 1e-3, (10, 6)),
                            A[10:20] + g.normal(0, 0.05, (10, 6)), A[20:21]])
        np.testing.assert_allclose(move_times(lim, A, B), _ruckig_times(lim, A, B), rtol=1e-9, atol=1e-12)


def test_a_collision_between_clear_ends_is_found_and_named():
    """Both ends clear, the straight joint segment between them sweeps the tool through the table: the
    check finds it and names the pair, and the oracle confirms the reported sample is too close."""
    from stiffpose.job.motion import check_path
    from stiffpose.scenario import load_scenario
    scene = load_scenario(CELL)
    prob = sp.load_problem(ROOT / "problems/drill_posture.toml")
    a = sp.plan_posture(scene, prob.holes[0], baselines=False).q
    b = sp.plan_posture(scene, prob.holes[9], baselines=False).q
    for q in (a, b):
        assert oracle.obstacles_clear(q, CELL, scene.clearance - 1e-9)
    chk = check_path(scene, np.stack([a, b]))
    assert not chk.ok and chk.pair[1] in ("worktable", "fixture block")
    d = oracle.body_obstacle_distances(chk.blocked, CELL)
    assert d[chk.pair[0]] < scene.clearance if chk.pair[0] in d else min(d.values()) < scene.clearance


def test_rrt_connect_frees_a_blocked_move_and_the_oracle_agrees():
    """A plate hole to the fixture face's back-branch posture: no straight joint move, RRT-Connect (OMPL)
    finds via-points; every segment densely sampled by the oracle stays clear and inside the limits."""
    from stiffpose.job.motion import check_path
    from stiffpose.job.sampling import rrt_connect
    from stiffpose.scenario import load_scenario
    scene = load_scenario(CELL)
    prob = sp.load_problem(ROOT / "problems/drill_posture.toml")
    a = sp.plan_posture(scene, prob.holes[0], baselines=False).q
    f1 = sp.plan_posture(scene, prob.holes[9], baselines=False).q.copy()   # back branch, J1 ≈ −144°
    f1[2] += 2 * np.pi            # J3 at +200° rather than −160° (the winding home reaches; the job picks it too)
    assert scene.robot.within_limits(f1) and scene.collision().feasible(f1)
    assert not check_path(scene, np.stack([a, f1])).ok
    vias = rrt_connect(scene, a, f1, checks=20_000)
    assert vias is not None and len(vias) >= 1
    pts = np.stack([a] + vias + [f1])
    r = scene.robot
    for x, y in zip(pts[:-1], pts[1:]):
        n = int(np.ceil(np.abs(y - x).max() / 0.01)) + 1                     # ≤ 0.01 rad per joint per sample
        for t in np.linspace(0, 1, n):
            q = x + t * (y - x)
            assert np.all(q >= r.lower - 1e-12) and np.all(q <= r.upper + 1e-12)
            assert oracle.obstacles_clear(q, CELL, scene.clearance / 2)


def test_path_check_agrees_with_exact_checks_at_every_sample():
    """The conservative-advancement check against the plain one (every densified sample checked exactly)
    on random segments near the table: the same first colliding sample, or both clear."""
    from stiffpose.job.motion import check_path, densify
    from stiffpose.scenario import load_scenario
    scene = load_scenario(CELL)
    cs = scene.collision()
    prob = sp.load_problem(ROOT / "problems/drill_posture.toml")
    base = sp.plan_posture(scene, prob.holes[4], baselines=False).q
    g = np.random.default_rng(5)
    outcomes = set()
    for _ in range(12):
        a, b = base + g.normal(0, 0.15, 6), base + g.normal(0, 0.15, 6)
        S, _ = densify(scene, np.stack([a, b]))
        plain = next((i for i, q in enumerate(S) if not cs.feasible(q)), -1)
        chk = check_path(scene, np.stack([a, b]))
        assert chk.ok == (plain < 0)
        if not chk.ok:
            assert chk.samples == plain + 1
        outcomes.add(chk.ok)
    assert outcomes == {True, False}                          # the sample has both kinds of segment


def test_path_check_agrees_with_exact_checks_where_the_wrist_folds():
    """The same on segments that fold the wrist onto the forearm (J5 from 1.6–2.4 to 1.8–2.6 rad, J4 and
    J6 turning): self pairs decide, whose distance only J5 and J6 change — the same first colliding sample
    as every sample checked exactly, and blocks met in the middle of a segment, not only at its start."""
    from stiffpose.job.motion import check_path, densify
    from stiffpose.scenario import load_scenario
    scene = load_scenario(CELL)
    cs = scene.collision()
    g = np.random.default_rng(1)
    inside = 0
    for _ in range(24):
        a = np.array([0.0, 0.2, -0.3, g.uniform(-1, 1), g.uniform(1.6, 2.4), g.uniform(-3, 3)])
        b = a + np.r_[g.normal(0, 0.05, 3), g.normal(0, 0.3, 3)]
        b[4] = g.uniform(1.8, 2.6)
        S, _ = densify(scene, np.stack([a, b]))
        plain = next((i for i, q in enumerate(S) if not cs.feasible(q)), -1)
        chk = check_path(scene, np.stack([a, b]))
        assert chk.ok == (plain < 0) and (chk.ok or chk.samples == plain + 1)
        if not chk.ok:
            assert chk.pair[0] == "link_4"                    # a self pair: link_4 with link_6 or the tool
            inside += plain > 0
    assert inside >= 3


def test_a_hole_s_own_depth_sets_its_feed():
    """depth from the hole (TOML or CSV column depth[mm]) overrides the process depth: the feed's end is
    that far along the axis (oracle FK from the URDF) and takes depth / feed speed."""
    from stiffpose.job.plan import Process, plan_job
    from stiffpose.planning.holes import read_holes
    from stiffpose.scenario import load_scenario
    scene = load_scenario(CELL)
    prob = sp.load_problem(ROOT / "problems/drill_posture.toml")
    h = prob.holes[4]
    deep = sp.Hole(h.point, h.axis, thrust=h.thrust, torque=h.torque, name="deep", depth=0.015, diameter=0.008)
    jp = plan_job(scene, [deep], np.zeros(6), limits_of(scene.robot), process=Process(gamma_step_deg=90.0))
    (hp,) = jp.holes
    tip = oracle.tcp_pose(hp.bottom, tcp_xyz=(0, 0, 0.22))[:3, 3]
    np.testing.assert_allclose(tip, h.point + 0.015 * h.axis, atol=1e-9)
    feed = next(m for m in jp.moves if m.kind == "feed")
    # 15 mm at 5 mm/s, ramped: a = v / 0.25 s, jerk a / 0.05 s — the closed form of the jerk-limited profile
    v, a, j = 0.005, 0.005 / 0.25, 0.005 / 0.25 / 0.05
    assert feed.duration_s == pytest.approx(0.015 / v + v / a + a / j, rel=1e-4)
    # 25 mm would push the chuck (modelled down to 20 mm above the drill tip) into the plate: refused, named
    too_deep = sp.Hole(h.point, h.axis, thrust=h.thrust, name="deeper", depth=0.025)
    with pytest.raises(sp.InfeasibleError, match="deeper: the feed collides: chuck ↔ worktable"):
        plan_job(scene, [too_deep], np.zeros(6), limits_of(scene.robot), process=Process(gamma_step_deg=90.0))
    import tempfile, os
    f = os.path.join(tempfile.mkdtemp(), "h.csv")
    open(f, "w").write("name,x,y,z,nx,ny,nz,thrust,depth[mm],diameter[mm]\nA,0.9,0,0.55,0,0,-1,250,25,8\n")
    (r,) = read_holes(f)
    assert r.depth == pytest.approx(0.025) and r.diameter == pytest.approx(0.008)
    with pytest.raises(sp.InputError, match="depth"):
        sp.Hole(h.point, h.axis, depth=-0.01)


@pytest.mark.parametrize("name", ["B3", "C2", "C3"])
def test_the_tool_turned_about_its_axis_stays_a_candidate(name):
    """At tolerance 0 the candidates are the postures as stiff as the optimum. Turning the drill about its
    own axis (J6 by ±30°: the tool axis is J6's) leaves the hole, the axis and the axial load — so the
    deflection — unchanged; such a twin must stay a candidate unless it collides (these were dropped
    at random by a round-off-tight comparison)."""
    prob = sp.load_problem(ROOT / "problems/drill_job.toml")
    scene = prob.scenario
    r = scene.robot
    h = next(x for x in prob.holes if x.name == name)
    opt = sp.plan_posture(scene, h, objective=prob.objective, baselines=False)
    c = hole_candidates(scene, h, opt, prob.process.tolerance, 30.0)
    T0 = oracle.tcp_pose(opt.q)
    found = 0
    for step in (np.pi / 6, -np.pi / 6):
        twin = opt.q + np.array([0, 0, 0, 0, 0, step])
        if not (r.lower[5] <= twin[5] <= r.upper[5]) or not scene.collision().report(twin).ok:
            continue
        Tt = oracle.tcp_pose(twin)
        assert np.abs(Tt[:3, 3] - T0[:3, 3]).max() < 1e-12 and Tt[:3, 2] @ T0[:3, 2] > 1 - 1e-12
        assert np.abs(c.q - twin).max(axis=1).min() < 1e-6
        found += 1
    assert found >= 1


def test_tour_polish_leaves_no_improving_move_written_here():
    """job.tour's 2-opt / Or-opt end: on small matrices (every node a neighbour) no 2-opt reversal and
    no move of a 1–3 node segment (either way round) to any other place shortens the cycle —
    enumerated here on plain lists; asymmetric costs pay for the reversed segment."""
    from stiffpose.job.tour import improve, nearest_neighbour

    def cost(M, t):
        return sum(M[t[k]][t[(k + 1) % len(t)]] for k in range(len(t)))

    def neighbours_of(t):
        n = len(t)
        for i in range(n):                                         # 2-opt: reverse t[i+1 … j]
            for j in range(i + 2, n):
                yield t[:i + 1] + t[i + 1:j + 1][::-1] + t[j + 1:]
        for L in (1, 2, 3):                                        # Or-opt: move a segment elsewhere
            for i in range(1, n - L + 1):
                seg, rest = t[i:i + L], t[:i] + t[i + L:]
                for k in range(len(rest)):
                    for s in (seg, seg[::-1]):
                        yield rest[:k + 1] + s + rest[k + 1:]

    g = np.random.default_rng(11)
    for trial in range(40):
        n = int(g.integers(5, 11))
        M = g.integers(1, 1000, (n, n))
        if trial % 2:
            M = M + M.T
        np.fill_diagonal(M, 0)
        t0 = nearest_neighbour(M)
        t, _ = improve(M, t0, 10 * n)
        t = [int(x) for x in t]
        assert t[0] == 0 and sorted(t) == list(range(n))
        assert cost(M.tolist(), t) <= cost(M.tolist(), [int(x) for x in t0])
        best_move = min(cost(M.tolist(), s) for s in neighbours_of(t))
        assert best_move >= cost(M.tolist(), t), (trial, t)
