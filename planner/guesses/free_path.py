"""A collision-free path through joint space, as the initial guess among obstacles.

The straight line from the initial to the final configuration often runs through an obstacle,
and a guess inside one stalls the NLP (the signed distance has no useful gradient at an
obstacle's centre, and IPOPT may report the problem infeasible from there). This provider
searches joint space instead: a lazy probabilistic roadmap (random configurations within pi of
the boundary configurations, clipped to the position limits, each joined to its nearest
neighbours; Dijkstra's shortest path from scipy, its edges checked only once they are on the
path, and dropped when they collide), shortened greedily, then traversed at constant speed over
the horizon guess at zero torque. Where the straight line is free the guess is the straight line
itself, so that obstacles off the way change nothing. A final angle fixed modulo 2 pi
(``wrap: true``) may be reached at its value or 2 pi either side, whichever the path reaches
first (a joint may only get round one way). A configuration is free when every
link capsule keeps ``initial_guess.free_path.clearance`` x ``scene.margin`` from every obstacle
(the planner's own signed distances, :func:`planner.tasks.obstacles.clearance_function`); an
edge is checked at steps that move no link point by more than the margin.

The dynamics are not considered: the path is where the NLP starts, not a plan.
"""

from __future__ import annotations

import itertools

import casadi as ca
import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra
from scipy.spatial import cKDTree

from ..errors import PlanningError
from ..ocp.guess import Guess
from ..tasks import TaskOCP
from ..tasks.obstacles import Scene, capsule_lengths, clearance_function, scene_of
from .base import GuessRequest, Provided
from .linear import linear_guess

_CHUNK = 256


class _Free:
    """Vectorized test of configurations against the obstacles."""

    def __init__(self, request: GuessRequest, scene: Scene) -> None:
        problem, robot = request.problem, request.task.robot
        self.f = clearance_function(problem, robot, scene).map(_CHUNK)
        self.required = float(problem.initial_guess.free_path.clearance) * float(problem.scene.margin)
        reach = float(np.sum(capsule_lengths(robot, scene)))
        self.step = max(float(problem.scene.margin), 1e-3) / (max(reach, 1e-6) * np.sqrt(robot.nq))
        """largest joint-space step [rad] along an edge: no link point moves by more than the
        margin (a point moves at most reach x |dq|_1 <= reach x sqrt(nq) x |dq|_2)."""
        self.evaluations = 0

    def clearance(self, q: np.ndarray) -> np.ndarray:
        """Least clearance [m] at each row of q."""
        out = np.empty(len(q))
        for i in range(0, len(q), _CHUNK):
            block = q[i : i + _CHUNK]
            padded = np.vstack([block, np.repeat(block[-1:], _CHUNK - len(block), axis=0)])
            values = np.asarray(self.f(ca.DM(padded.T)))
            out[i : i + len(block)] = values.min(axis=0)[: len(block)]
        self.evaluations += len(q)
        return out

    def free(self, q: np.ndarray) -> np.ndarray:
        return self.clearance(q) >= self.required

    def edge_free(self, a: np.ndarray, b: np.ndarray) -> bool:
        n = max(2, int(np.ceil(np.linalg.norm(b - a) / self.step)) + 1)
        s = np.linspace(0.0, 1.0, n)[:, None]
        return bool(np.all(self.free(a + s * (b - a))))


def free_waypoints(request: GuessRequest, scene: Scene | None = None) -> np.ndarray:
    """The shortened collision-free path from the initial to the final configuration guess,
    as waypoints (k, nq) [rad] (``scene``: the problem's, :func:`scene_of`, if at hand).

    Raises:
        PlanningError: no free path after ``rounds`` rounds of samples (naming the numbers).
    """
    spec = request.problem.initial_guess.free_path
    task = request.task
    nq = task.robot.nq
    q0 = task.x0_guess[:nq]
    lower, upper = task.x_bounds[0][:nq], task.x_bounds[1][:nq]
    goals = _goals(task, nq, lower, upper)
    test = _Free(request, scene or scene_of(request.problem, task.robot))
    for qT in sorted(goals, key=lambda g: float(np.linalg.norm(g - q0))):
        if test.edge_free(q0, qT):
            return np.array([q0, qT])
    lo = np.maximum(np.minimum(q0, goals.min(axis=0)) - np.pi, lower)
    hi = np.minimum(np.maximum(q0, goals.max(axis=0)) + np.pi, upper)
    rng = np.random.default_rng(spec.seed)
    nodes = np.vstack([q0, goals])
    for round_ in range(spec.rounds):
        batch = rng.uniform(lo, hi, size=(spec.samples * nq, nq))
        nodes = np.vstack([nodes, batch[test.free(batch)]])
        path = _search(nodes, test, spec.neighbours, len(goals))
        if path is not None:
            path = _shorten(path, test)
            request.log(
                f"  free path: {len(path)} waypoints, from {len(nodes)} free configurations "
                f"(round {round_ + 1}; {test.evaluations} configurations tested)"
            )
            return path
    raise PlanningError(
        f"no collision-free path between the initial and final configurations: {len(nodes) - 2} free "
        f"of {spec.rounds * spec.samples * nq} random configurations, none joined them "
        f"(clearance {test.required:g} m from every obstacle)"
    )


def _goals(task: TaskOCP, nq: int, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """The final configurations the path may end at (rows): the final guess, and for each joint
    whose final angle is fixed modulo 2 pi (``wrap: true``) also that angle 2 pi either side,
    within the position limits (a wrapped goal may be reachable only the other way round)."""
    qT = np.asarray(task.xT_guess[:nq], dtype=float)
    wrapped = [i for i, e in enumerate(task.final[:nq]) if e.wrap][:3]  # at most 27 goals
    out = []
    for shift in itertools.product((0.0, -2 * np.pi, 2 * np.pi), repeat=len(wrapped)):
        g = qT.copy()
        g[wrapped] += shift
        if np.all(g >= lower) and np.all(g <= upper):
            out.append(g)
    return np.array(out)


def _search(nodes: np.ndarray, test: _Free, k: int, goals: int = 1) -> np.ndarray | None:
    """Lazy shortest path from node 0 to the nearest of nodes 1 .. ``goals`` on the
    k-nearest-neighbour graph."""
    n = len(nodes)
    k = min(k, n - 1)
    dist, idx = cKDTree(nodes).query(nodes, k + 1)
    rows, cols, weights = [], [], []
    for i in range(n):
        for d, j in zip(dist[i, 1:], idx[i, 1:], strict=True):
            rows.append(i)
            cols.append(int(j))
            weights.append(float(d) + 1e-12)
    edges = {}
    for i, j, w in zip(rows, cols, weights, strict=True):
        edges[min(i, j), max(i, j)] = w
    known: dict[tuple[int, int], bool] = {}
    while True:
        keys = list(edges)
        a = [i for i, _ in keys] + [j for _, j in keys]
        b = [j for _, j in keys] + [i for i, _ in keys]
        w = [edges[key] for key in keys] * 2
        graph = csr_matrix((w, (a, b)), shape=(n, n))
        distance, previous = dijkstra(graph, indices=0, return_predecessors=True)
        end = 1 + int(np.argmin(distance[1 : 1 + goals]))
        if not np.isfinite(distance[end]):
            return None
        chain = [end]
        while chain[-1] != 0:
            chain.append(int(previous[chain[-1]]))
        chain.reverse()
        blocked = False
        for i, j in zip(chain[:-1], chain[1:], strict=True):
            key = (min(i, j), max(i, j))
            if key not in known:
                known[key] = test.edge_free(nodes[i], nodes[j])
            if not known[key]:
                del edges[key]
                blocked = True
        if not blocked:
            return nodes[chain]


def _shorten(path: np.ndarray, test: _Free) -> np.ndarray:
    """Greedy shortcuts: from each kept waypoint, straight to the farthest one it sees."""
    out, i = [path[0]], 0
    while i < len(path) - 1:
        j = len(path) - 1
        while j > i + 1 and not test.edge_free(path[i], path[j]):
            j -= 1
        out.append(path[j])
        i = j
    return np.array(out)


def path_guess(task: TaskOCP, waypoints: np.ndarray) -> Guess:
    """The waypoints traversed at constant joint-space speed over the horizon guess, at zero
    torque (as the straight-line guess, :func:`planner.guesses.linear_guess`, is)."""
    ocp = task.ocp
    T = float(ocp.T or ocp.T_guess)
    lengths = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(waypoints, axis=0), axis=1))]
    total = lengths[-1]

    def state(t):
        s = total * np.clip(np.atleast_1d(np.asarray(t, dtype=float)) / T, 0.0, 1.0)
        ds = np.full(len(s), total / T)
        q = np.column_stack([np.interp(s, lengths, w) for w in waypoints.T])
        k = np.clip(np.searchsorted(lengths, s, side="right") - 1, 0, len(waypoints) - 2)
        direction = (waypoints[k + 1] - waypoints[k]) / np.diff(lengths)[k][:, None]
        return np.hstack([q, direction * ds[:, None]])

    def control(t):
        return np.zeros((len(np.atleast_1d(t)), ocp.nu))

    return Guess(state, control, T, "free_path", {"waypoints": len(waypoints)})


def provide(request: GuessRequest) -> Provided:
    """The free path's guess (the straight line where the problem has no obstacles)."""
    scene = scene_of(request.problem, request.task.robot)
    if scene is None:
        return Provided([linear_guess(request.task)])
    waypoints = free_waypoints(request, scene)
    if len(waypoints) == 2 and np.array_equal(waypoints[1], request.task.xT_guess[: len(waypoints[1])]):
        return Provided([linear_guess(request.task)])
    return Provided([path_guess(request.task, waypoints)])
