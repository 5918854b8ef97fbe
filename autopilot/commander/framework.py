"""The failsafe state machine, ported from PX4's FailsafeBase (commander/failsafe/framework.cpp).

Each update, the subclass (:class:`~.failsafe.Failsafe`) reports every condition that fails
with the action its parameter asks for (:meth:`Framework.fail`); the framework keeps one
action per condition and selects the most severe one:

* an action outlives its condition as its clear condition says (PX4's ClearCondition):
  at once, at the next mode change or disarm, at the next disarm, or never;
* COM_FAIL_ACT_T: a new action (other than Warn, Hold, Disarm, Terminate) first holds for
  that long ("the user may realize"), then acts; the delay recharges at a quarter of the
  elapsed time when no delay runs, so a toggling condition still acts at some point;
* user takeover: a mode change while a failsafe acts (Hold, RTL, Land, Descend) hands the
  vehicle back to the user if every active action allows it; it lasts while the conditions
  last, and a new condition with an action of Hold or worse ends it;
* an action the vehicle cannot fly (the state it needs is invalid) falls back along
  Hold -> RTL -> Land -> Descend -> Terminate;
* already landing, RTL becomes a warning; already returning, RTL is not restarted.

Pure: the simulation time comes with each update. No allocation on a step without a
failing condition (the action templates are built once per configuration).
"""

from __future__ import annotations

from ..navigator.events import SEVERITY_CRITICAL, SEVERITY_EMERGENCY, SEVERITY_WARNING
from ..navigator.modes import FlightMode
from .actions import Action, Cause, Clear, Options, Takeover
from .requirements import can_run


_DELAYABLE = frozenset({Action.FALLBACK_POSCTRL, Action.FALLBACK_ALTCTRL, Action.FALLBACK_STAB,
                        Action.RTL, Action.LAND, Action.DESCEND})
"""Actions COM_FAIL_ACT_T delays (all but None, Warn, Hold, Disarm, Terminate)."""

_TAKEOVER_ACTIONS = frozenset({Action.HOLD, Action.RTL, Action.LAND, Action.DESCEND})

_FALLBACK_CHAIN = ((Action.FALLBACK_POSCTRL, FlightMode.POSITION), (Action.FALLBACK_ALTCTRL, FlightMode.ALTITUDE),
                   (Action.FALLBACK_STAB, FlightMode.STABILIZED), (Action.HOLD, FlightMode.HOLD),
                   (Action.RTL, FlightMode.RETURN), (Action.LAND, FlightMode.LAND),
                   (Action.DESCEND, FlightMode.DESCEND))
_CHAIN_START = {action: i for i, (action, _) in enumerate(_FALLBACK_CHAIN)}


class Framework:
    """PX4's FailsafeBase. Subclasses implement :meth:`check_state_and_mode` (calling
    :meth:`fail` for each failing condition) and :meth:`check_mode_fallback`."""

    def __init__(self, fail_act_t_s: float):
        self.fail_act_t_s = fail_act_t_s
        self.actions: dict[int, Options] = {}
        self.selected = Action.NONE             # the action in force
        self.delayed_action = Action.NONE       # what the COM_FAIL_ACT_T Hold leads to
        self.cause = Cause.GENERIC              # the cause of the selected action
        self.user_takeover_active = False
        self.delay_s = 0.0                      # > 0: Hold, then act when it reaches 0
        self.start_delay_s = fail_act_t_s
        self.notices: list[tuple[int, str]] = []    # (MAV_SEVERITY, text) for STATUSTEXT
        self._last_update_s: float | None = None
        self._last_armed = False
        self._last_user_mode = None
        self._pending_cause: Cause | None = None
        self._invalid = 0

    def configure(self, fail_act_t_s: float) -> None:
        """COM_FAIL_ACT_T changed (PX4's updateParams: the start delay restarts from it)."""
        self.fail_act_t_s = self.start_delay_s = fail_act_t_s

    @property
    def in_failsafe(self) -> bool:
        return self.selected > Action.WARN

    def takeover_allowed(self) -> bool:
        """Would a mode change by the user take over now? (True when no failsafe acts.)"""
        if not self.in_failsafe:
            return True
        if self.selected not in _TAKEOVER_ACTIONS:
            return False
        allow = Takeover.ALWAYS
        for a in self.actions.values():
            if a.action is not Action.NONE and a.takeover > allow:
                allow = a.takeover
        return allow <= Takeover.ALWAYS_MODE_SWITCH_ONLY

    # -- the update ------------------------------------------------------------------------
    def update(self, t_s: float, armed: bool, user_mode, user_mode_updated: bool, invalid: int):
        """One update at simulation time ``t_s``; returns the (possibly changed) user mode.

        ``invalid`` is the bitmask of :mod:`.requirements` flags that stop modes now.
        """
        if self._last_update_s is None:
            self._last_update_s = t_s
        dt = t_s - self._last_update_s
        if (not self.actions and self.selected is Action.NONE and self.delay_s == 0.0
                and armed == self._last_armed and not user_mode_updated
                and user_mode is self._last_user_mode and not self.might_fail(armed, user_mode, invalid)):
            if self.start_delay_s < self.fail_act_t_s:      # quiet: nothing can change but this
                self._update_start_delay(dt, False)
            self._last_update_s = t_s
            return user_mode
        self._invalid = invalid
        if armed != self._last_armed:
            self._remove(Clear.ON_DISARM)
            self._remove(Clear.ON_MODE_CHANGE_OR_DISARM)
            self.user_takeover_active = False
        user_mode_updated = user_mode_updated or self._last_user_mode != user_mode
        if user_mode_updated or self.user_takeover_active:
            self._remove(Clear.ON_MODE_CHANGE_OR_DISARM)
        self.delay_s = max(self.delay_s - dt, 0.0)
        self.check_state_and_mode(t_s, armed, user_mode)
        self._remove_not_activated()
        if self.delay_s > 0.0 and (self.selected > Action.HOLD or self.user_takeover_active
                                   or not can_run(FlightMode.HOLD, invalid)):
            self.delay_s = 0.0
        action, delayed, cause, mode, takeover = self._select(armed, user_mode, user_mode_updated)
        self._update_start_delay(dt, delayed is not Action.NONE)
        if action > self.selected:
            self._notify(action, delayed, cause)
        elif self._pending_cause is not None:
            self._notify(Action.WARN, Action.NONE, self._pending_cause)
        self._pending_cause = None
        self._last_user_mode = mode
        self.user_takeover_active = takeover
        self.selected, self.delayed_action, self.cause = action, delayed, cause
        self._last_update_s = t_s
        self._last_armed = armed
        return mode

    def check_state_and_mode(self, t_s: float, armed: bool, user_mode) -> None:
        raise NotImplementedError

    def might_fail(self, armed: bool, user_mode, invalid: int) -> bool:
        """False only if :meth:`check_state_and_mode` would report nothing and change no state
        (the quiet step, nearly every step, skips the rest). Subclasses override it."""
        return True

    def check_mode_fallback(self, user_mode) -> Action:
        raise NotImplementedError

    def fail(self, caller_id: int, template: Options) -> None:
        """FailsafeBase::checkFailsafe for a failing condition: keep (or add) its action."""
        found = self.actions.get(caller_id)
        if found is not None:
            found.state_failure = found.activated = True
            found.action = template.action          # the action may change, the rest stays
            return
        o = template.copy(caller_id)
        o.state_failure = o.activated = True
        if o.takeover is Takeover.AUTO:
            if self.fail_act_t_s > 0.1:
                # PX4 starts the delay for any action but Warn, None included (a disabled
                # condition would then shorten a later failsafe's wait): here only for actions
                if o.action > Action.WARN and self.delay_s == 0.0:
                    self.delay_s = self.start_delay_s
                o.takeover = Takeover.ALWAYS
            else:
                o.takeover = Takeover.ALWAYS_MODE_SWITCH_ONLY
        if o.action is not Action.NONE:
            self._pending_cause = o.cause
        if o.action >= Action.HOLD:
            self.user_takeover_active = False
        self.actions[caller_id] = o

    # -- internals -------------------------------------------------------------------------
    def _remove(self, clear: Clear) -> None:
        """Remove the actions whose condition cleared and whose clear condition is ``clear``."""
        if self.actions:
            for key in [k for k, a in self.actions.items() if not a.state_failure and a.clear is clear]:
                del self.actions[key]

    def _remove_not_activated(self) -> None:
        """A condition not reported failing this update is valid: its action goes or stays
        by its clear condition (FailsafeBase::removeNonActivatedActions + removeAction)."""
        if not self.actions:
            return
        for key, a in list(self.actions.items()):
            if not a.activated:
                if a.clear is Clear.WHEN_CONDITION_CLEARS:
                    del self.actions[key]
                    continue
                a.state_failure = False
            a.activated = False

    def _select(self, armed: bool, user_mode, user_mode_updated: bool):
        """FailsafeBase::getSelectedAction -> (action, delayed action, cause, user mode, takeover)."""
        if user_mode is FlightMode.TERMINATION or self.selected is Action.TERMINATE:
            return Action.TERMINATE, Action.NONE, self.cause, user_mode, False
        if not armed:
            return Action.NONE, Action.NONE, Cause.GENERIC, user_mode, False
        selected, cause, allow = Action.NONE, Cause.GENERIC, Takeover.ALWAYS
        for a in self.actions.values():
            if a.action is Action.NONE:
                continue
            if a.takeover > allow:
                allow = a.takeover
            if a.action > selected:
                selected, cause = a.action, a.cause
        delayed, takeover = Action.NONE, False
        if (self.delay_s > 0.0 and not self.user_takeover_active
                and allow <= Takeover.ALWAYS_MODE_SWITCH_ONLY and selected in _DELAYABLE):
            delayed, selected, allow = selected, Action.HOLD, Takeover.ALWAYS_MODE_SWITCH_ONLY
        wants = user_mode_updated and self.selected > Action.WARN       # a mode switch, no sticks
        allowed = (allow in (Takeover.ALWAYS, Takeover.ALWAYS_MODE_SWITCH_ONLY)
                   and (self.user_takeover_active or wants))
        if selected in _TAKEOVER_ACTIONS and allowed:
            selected, takeover, delayed = Action.WARN, True, Action.NONE
            fallback = self.check_mode_fallback(user_mode)
            if fallback > selected:
                selected = fallback
        if selected in _CHAIN_START:
            selected, cause = self._feasible(selected, cause)
        invalid = self._invalid
        if (user_mode is FlightMode.LAND and Action.RTL in (selected, delayed)
                and can_run(FlightMode.LAND, invalid)) or (
                user_mode is FlightMode.RETURN and Action.RTL in (selected, delayed)
                and can_run(FlightMode.RETURN, invalid)):
            selected, delayed = Action.WARN, Action.NONE
        return selected, delayed, cause, user_mode, takeover

    def _feasible(self, action: Action, cause: Cause) -> tuple[Action, Cause]:
        """The first action from ``action`` down PX4's fallback chain whose mode can run."""
        for i in range(_CHAIN_START[action], len(_FALLBACK_CHAIN)):
            candidate, mode = _FALLBACK_CHAIN[i]
            if can_run(mode, self._invalid):
                return candidate, cause
            cause = Cause.GENERIC
        return Action.TERMINATE, Cause.GENERIC

    def _update_start_delay(self, dt: float, delay_active: bool) -> None:
        if delay_active:
            self.start_delay_s = max(self.start_delay_s - dt, 0.0)
        else:
            self.start_delay_s = min(self.start_delay_s + dt / 4.0, self.fail_act_t_s)

    def _notify(self, action: Action, delayed: Action, cause: Cause) -> None:
        """FailsafeBase::notifyUser, as the STATUSTEXT of its event (QGroundControl shows the
        event's text and severity)."""
        what = cause.text[:1].upper() + cause.text[1:]
        if action is Action.HOLD and delayed is not Action.NONE:
            delay = int(self.delay_s + 0.5)
            head = what if cause is not Cause.GENERIC else "Failsafe activated"
            self.notices.append((SEVERITY_CRITICAL, f"{head}: switching to {delayed.text} in {delay} seconds"))
        elif action is Action.WARN:
            text = _WARNINGS.get(cause)
            if text is not None:
                self.notices.append(text)
            else:
                self.notices.append((SEVERITY_WARNING, f"Failsafe warning: {cause.text}".rstrip(": ")))
        elif cause is Cause.GENERIC:
            if action in (Action.DESCEND, Action.FALLBACK_ALTCTRL, Action.FALLBACK_STAB):
                self.notices.append((SEVERITY_CRITICAL,
                                     f"Failsafe activated: Autopilot disengaged, switching to {action.text}"))
            else:
                self.notices.append((SEVERITY_CRITICAL, f"Failsafe activated: switching to {action.text}"))
        else:
            self.notices.append((SEVERITY_CRITICAL, f"{what}: switching to {action.text}"))


_WARNINGS = {
    Cause.BATTERY_LOW: (SEVERITY_WARNING, "Low battery level, return advised"),
    Cause.BATTERY_CRITICAL: (SEVERITY_CRITICAL, "Critical battery level, land now"),
    Cause.BATTERY_EMERGENCY: (SEVERITY_EMERGENCY, "Emergency battery level, land immediately"),
    Cause.REMAINING_FLIGHT_TIME_LOW: (SEVERITY_WARNING, "Low remaining flight time, return advised"),
}
"""PX4's warning events for the battery causes (framework.cpp notifyUser)."""

