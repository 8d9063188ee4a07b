"""Many (start, goal) pairs in one call: per distinct start, point-to-point searches or one
SetInit, run in parallel.

A benchmark scenario (MovingAI ``.scen``) or a fleet's job list gives pairs, and nearly every
pair can have its own start. SetInit is the expensive step (per start), GetGoal is cheap (per
goal), and the point-to-point search (``planning/point_to_point.py``) answers one goal without
a SetInit, so pairs are grouped by start: a start with at most ``P2P_MAX_GOALS`` goals gets
one search per goal, any other one SetInit answering all its goals at once (``method`` forces
either). Both give the same answers. The groups are independent, so they run on ``jobs``
local processes or on a Dask cluster; either way rows come back in input order and equal the
serial answer exactly (each group is computed the same way wherever it runs).

Only the public API is used (``Map.set_init``, ``Init.get_goals``), so coordinates and lengths
are in the map's frame here as everywhere.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, replace

import numpy as np

from cdt_cli.budget import DEFAULT_MAX_PIECES, check_limit
from cdt_cli.errors import CdtError
from cdt_cli.planning.result import GoalResult

# A start with at most this many goals is answered by point-to-point searches, one with more by
# one SetInit: the SetInit + GetGoal time of one start over one Map.path, measured on MovingAI
# maps of four suites (bench/bench_point_to_point.py, docs/point_to_point.md), is 25-55.
P2P_MAX_GOALS = 24
METHODS = ("auto", "setinit", "p2p")

# Groups per task sent to a worker: enough to keep every worker busy to the end, few enough
# that sending a task costs little next to its SetInits.
TASKS_PER_WORKER = 4


@dataclass(frozen=True)
class Answering:
    """How each start is answered, sent with the groups to every worker: ``method`` "auto"
    (point-to-point for a start with few goals, else SetInit), "setinit" or "p2p"; and
    SetInit's pieces budget."""

    method: str = "auto"
    max_pieces: int = DEFAULT_MAX_PIECES

    def searches(self, goals: list) -> bool:
        """Whether a start with these goals is answered by point-to-point searches."""
        return self.method == "p2p" or (self.method == "auto" and len(goals) <= P2P_MAX_GOALS)


@dataclass
class PairResult:
    """The answer for one (start, goal) pair, in the map's frame."""

    start: tuple[float, float]
    result: GoalResult  # of the goal from that start

    @property
    def goal(self) -> tuple[float, float]:
        return self.result.goal

    @property
    def reachable(self) -> bool:
        return self.result.reachable

    @property
    def length(self) -> float:
        return self.result.length

    @property
    def path(self) -> np.ndarray | None:
        return self.result.path

    @property
    def error(self) -> str | None:
        return self.result.error

    @property
    def turns(self) -> int:
        return self.result.turns

    def to_json(self) -> dict:
        return {"start": list(self.start), **self.result.to_json()}


Group = tuple[tuple[float, float], list[int], list[tuple[float, float]]]


def group_by_start(starts: np.ndarray, goals: np.ndarray) -> list[Group]:
    """Pairs grouped by start (exactly equal coordinates), in order of first appearance.

    Each group is (start, row numbers, goals); a group's rows keep their input order.
    """
    index: dict[tuple[float, float], int] = {}
    groups: list[Group] = []
    for i, (s, g) in enumerate(zip(starts.tolist(), goals.tolist(), strict=True)):
        key = (s[0], s[1])
        k = index.setdefault(key, len(groups))
        if k == len(groups):
            groups.append((key, [], []))
        groups[k][1].append(i)
        groups[k][2].append((g[0], g[1]))
    return groups


def answer_group(
    m, start: tuple[float, float], goals: list[tuple[float, float]], how: Answering
) -> list:
    """The GoalResults of one start's goals, in order: point-to-point searches for a few goals
    (``how.searches``), else one SetInit and GetGoal for each.

    A start that is not free is not an error of the whole call: its rows say why.
    """
    try:
        if how.searches(goals):
            return m.path_results(start, goals)
        init = m.set_init(start, max_pieces=how.max_pieces)
    except CdtError as e:
        return [GoalResult(g, False, math.inf, None, str(e)) for g in goals]
    return init.get_goals(goals)


def answer_groups(m, groups: list[Group], how: Answering) -> list[list]:
    """``answer_group`` for several groups (one task of a worker); the point-to-point groups
    are answered together, their starts and goals checked in one vectorised pass."""
    few = [how.searches(goals) for _, _, goals in groups]
    starts = [start for (start, _, goals), f in zip(groups, few, strict=True) if f for _ in goals]
    goals = [g for (_, _, gs), f in zip(groups, few, strict=True) if f for g in gs]
    searched = iter(m.pair_results(starts, goals) if goals else [])
    return [
        [next(searched) for _ in group[2]]
        if f
        else answer_group(m, group[0], group[2], replace(how, method="setinit"))
        for group, f in zip(groups, few, strict=True)
    ]


def default_jobs() -> int:
    """Every core this process may use."""
    try:
        return max(len(os.sched_getaffinity(0)), 1)
    except AttributeError:  # not Linux
        return max(os.cpu_count() or 1, 1)


def pairs(
    m,
    starts,
    goals,
    *,
    jobs: int | None = None,
    scheduler: str | None = None,
    method: str = "auto",
    max_pieces: int = DEFAULT_MAX_PIECES,
) -> list[PairResult]:
    """Answer every pair (starts[i], goals[i]), grouped by start.

    ``jobs``: local worker processes (default and at most: every core; 1 runs in this
    process); ``scheduler``: the ``tcp://`` address of a Dask scheduler to run the groups on
    instead; ``method``: "auto" (point-to-point for a start with few goals, else SetInit),
    "setinit" or "p2p"; ``max_pieces``: each SetInit's budget (a start past it fails its rows).
    """
    if method not in METHODS:
        raise CdtError(f"method must be one of {', '.join(METHODS)}, got {method!r}")
    s = _pairs_array(starts, "starts")
    g = _pairs_array(goals, "goals")
    if len(s) != len(g):
        raise CdtError(f"{len(s)} starts but {len(g)} goals: pairs need one of each")
    if jobs is not None and jobs < 1:
        raise CdtError(f"jobs must be at least 1, got {jobs}")
    if scheduler is not None:
        scheduler = check_scheduler_address(scheduler)  # before any work
    groups = group_by_start(s, g)
    how = Answering(method, check_limit(max_pieces, "--max-pieces"))  # before any work
    if scheduler is not None:
        answers = _run_dask(m, groups, scheduler, how)
    else:  # more processes than cores only compete for them (and --jobs 300 would start 300)
        answers = _run_local(m, groups, min(jobs or default_jobs(), default_jobs()), how)
    out: list[PairResult | None] = [None] * len(s)
    for (start, rows, _), results in zip(groups, answers, strict=True):
        for i, r in zip(rows, results, strict=True):
            out[i] = PairResult(start, r)
    return out  # type: ignore[return-value]


def _pairs_array(points, what: str) -> np.ndarray:
    a = np.asarray(points, dtype=np.float64)
    if a.ndim != 2 or a.shape[1] != 2:
        raise CdtError(f"{what} must be an (N, 2) array, got shape {a.shape}")
    return a


def _tasks(groups: list[Group], workers: int) -> list[list[Group]]:
    """Consecutive runs of groups, about ``TASKS_PER_WORKER`` per worker."""
    n = max(1, min(len(groups), workers * TASKS_PER_WORKER))
    size = -(-len(groups) // n)
    return [groups[i : i + size] for i in range(0, len(groups), size)]


_WORKER_MAP = None
_WORKER_HOW = Answering()


def _init_worker(m, how: Answering) -> None:
    global _WORKER_MAP, _WORKER_HOW
    _WORKER_MAP, _WORKER_HOW = m, how


def _worker_task(groups: list[Group]) -> list[list]:
    return answer_groups(_WORKER_MAP, groups, _WORKER_HOW)


def _run_local(m, groups: list[Group], jobs: int, how: Answering) -> list[list]:
    """Groups on ``jobs`` processes (the map is sent once per process, not per task).

    The first group is answered here before the workers start: that loads the compiled
    kernels once, and forked workers inherit them instead of each loading its own.
    """
    jobs = min(jobs, len(groups))
    if jobs <= 1:
        return answer_groups(m, groups, how)
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor

    first = answer_groups(m, groups[:1], how)
    jobs = min(jobs, len(groups) - 1)
    start_method = "fork" if "fork" in mp.get_all_start_methods() else "spawn"
    with ProcessPoolExecutor(
        max_workers=jobs,
        mp_context=mp.get_context(start_method),
        initializer=_init_worker,
        initargs=(m, how),
    ) as pool:
        parts = list(pool.map(_worker_task, _tasks(groups[1:], jobs)))
    return first + [answer for part in parts for answer in part]


#: How long a Dask run waits to connect and for a first worker (``CDT_SCHEDULER_TIMEOUT``).
SCHEDULER_TIMEOUT = 30.0


def scheduler_timeout(env=os.environ) -> float:
    """Seconds to wait for a Dask scheduler and its first worker: ``$CDT_SCHEDULER_TIMEOUT``
    (read by the strict parser, at most a day), else SCHEDULER_TIMEOUT."""
    from cdt_cli.numbers import parse_float

    text = env.get("CDT_SCHEDULER_TIMEOUT")
    if not text:
        return SCHEDULER_TIMEOUT
    seconds = parse_float(text, "CDT_SCHEDULER_TIMEOUT")
    if not 0 < seconds <= 86400:
        raise CdtError(f"CDT_SCHEDULER_TIMEOUT must be 0 to 86400 seconds, got {text}")
    return seconds


def check_scheduler_address(address: str) -> str:
    """A plain TCP address (``tcp://host:port`` or ``host:port``), or the ``inproc://`` one
    of a cluster in this very process: other Dask transports (ucx://, tls://, ws://) need a
    setup of their own (TLS certificates, UCX) that cdt cannot pass on, and would fail deep
    inside the client."""
    scheme, sep, rest = address.partition("://")
    if scheme == "inproc" and rest:
        return address
    if not sep:
        scheme, rest = "tcp", address
    host, colon, port = rest.rpartition(":")
    if scheme != "tcp" or not colon or not host or not port.isascii() or not port.isdigit():
        raise CdtError(
            f"--scheduler {address!r}: expected tcp://HOST:PORT (only plain TCP is supported)"
        )
    return f"tcp://{rest}"


def _run_dask(m, groups: list[Group], address: str, how: Answering) -> list[list]:
    """Groups as tasks on a Dask cluster; the map is broadcast to every worker once (it
    pickles as arrays, its compiled kernels rebuilt on the worker)."""
    try:
        from distributed import Client
    except ImportError:
        raise CdtError("--scheduler needs dask.distributed: pip install 'cdt-cli[dask]'") from None
    timeout = scheduler_timeout()
    try:
        client = Client(address, timeout=timeout)
    except Exception as e:  # noqa: BLE001 - whatever answers there is not a Dask scheduler
        raise CdtError(
            f"cannot reach the Dask scheduler at {address}: {type(e).__name__}: {e}"
        ) from None
    with client:
        try:
            client.wait_for_workers(1, timeout=timeout)
        except (TimeoutError, OSError):
            raise CdtError(
                f"the Dask scheduler at {address} has no workers (waited {timeout:g} s; "
                "start one with: dask worker " + address + ")"
            ) from None
        workers = max(len(client.scheduler_info().get("workers", {})), 1)
        shared = client.scatter(m, broadcast=True)
        tasks = _tasks(groups, workers)
        futures = client.map(
            answer_groups, [shared] * len(tasks), tasks, [how] * len(tasks), pure=False
        )
        try:
            parts = client.gather(futures)
        except _cluster_failures() as e:
            # the cluster, not cdt: a worker killed (out of memory, shut down), the connection
            # lost, the work cancelled (a worker's own CdtError comes back as itself)
            raise CdtError(
                f"the Dask cluster at {address} lost the work: {type(e).__name__}: {e}"
            ) from None
    return [answer for part in parts for answer in part]


def _cluster_failures() -> tuple[type[BaseException], ...]:
    """The exceptions by which dask.distributed says that a cluster failed a task."""
    from concurrent.futures import CancelledError

    from distributed import KilledWorker
    from distributed.comm.core import CommClosedError

    return (KilledWorker, CommClosedError, CancelledError, TimeoutError, OSError)
