"""A plan in flight: its tasks flown in order, one control step at a time."""

from __future__ import annotations

import numpy as np

from ..core import VehicleState


class Plan:
    """The tasks of one mode or mission item (see :mod:`.tasks`), flown in order.

    Each :meth:`step` flies the current task; a task that completes hands over to the
    next one within the same step, so a plan never loses a control step between tasks.
    """

    def __init__(self, tasks: list):
        self.tasks = list(tasks)
        self.finished = False           # the last task has completed (reported once)
        self._started = None

    @property
    def task(self):
        """The task being flown (None for an empty plan)."""
        return self.tasks[0] if self.tasks else None

    def step(self, t_s: float, state: VehicleState,
             on_ground: bool) -> tuple[np.ndarray | None, float | None, bool]:
        """(target, yaw, just finished): the raw position setpoint of the current task (None
        for an empty plan), the yaw of a task that starts now (None: keep the current one),
        and True in the one step in which the last task completes."""
        yaw = None
        while self.tasks:
            task = self.tasks[0]
            if task is not self._started:
                self._started = task
                if task.yaw_rad is not None:
                    yaw = task.yaw_rad
            target, done = task.step(t_s, state, on_ground)
            if done and len(self.tasks) > 1:
                self.tasks.pop(0)
                continue
            return target, yaw, self._finish(done)
        return None, yaw, self._finish(True)

    def _finish(self, done: bool) -> bool:
        just = done and not self.finished
        self.finished |= done
        return just
