"""Planning stage: the rests-on DAG of a chunk plan, durations, UAV assignment and the fleet schedule."""

from .build import build_task_graph
from .dependencies import build_dependency_graph, check_print_order
from .errors import PlanningError
from ..geometry.separation import Separation, separation
from .taskgraph import ChunkTask, Schedule, Slot, TaskGraph
from .validate import violations

__all__ = [
    "ChunkTask",
    "PlanningError",
    "Schedule",
    "Separation",
    "Slot",
    "TaskGraph",
    "build_dependency_graph",
    "build_task_graph",
    "check_print_order",
    "separation",
    "violations",
]
