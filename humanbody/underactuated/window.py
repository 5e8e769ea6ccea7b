"""A trial's own single support as the interval of the underactuated model.

[`trial_single_support`][humanbody.underactuated.window.trial_single_support] finds the single
support of one leg in a trial (the other foot's toe-off to its heel strike), places it in the
stance leg's gait cycle and returns the trial and the configuration to fit
(``humanbody simulate --opensim-setup``).

Examples:
    >>> from humanbody.io.winter import load_winter_trial
    >>> from humanbody.model.load import load_model
    >>> from humanbody.model.subjects import winter_subject
    >>> window = trial_single_support(load_winter_trial(load_model(winter_subject())))
    >>> window.cycle_source
    'heel strikes'
    >>> round(window.config.start_pct, 1), round(window.config.end_pct, 1)
    (10.9, 50.0)
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from .._validate import one_of
from ..exceptions import InputError
from ..trial.record import Trial
from .config import SIDES, UnderactuatedConfig

__all__ = ["TrialWindow", "trial_single_support"]


@dataclass(frozen=True, eq=False)
class TrialWindow:
    """A trial's single support of one leg, ready for
    [`fit_underactuated`][humanbody.underactuated.fit.fit_underactuated].

    Attributes:
        trial: The trial, its trajectory's ``cycle_pct`` the stance leg's gait cycle (below).
        config: The configuration with ``start_pct``/``end_pct`` at the window.
        window_s: (the other foot's toe-off, its next heel strike) [s].
        cycle_start_s: The stance leg's heel strike at 0 % [s].
        cycle_duration_s: Its cycle's duration [s].
        cycle_source: How the cycle was found (``"heel strikes"``: two heel strikes of the
            stance leg; ``"opposite heel strike at 50 %"``: one, the cycle twice the heel
            strike → opposite heel strike interval; ``"trajectory"``: the trajectory's own).
    """

    trial: Trial
    config: UnderactuatedConfig
    window_s: tuple[float, float]
    cycle_start_s: float
    cycle_duration_s: float
    cycle_source: str


def trial_single_support(
    trial: Trial, config: UnderactuatedConfig | None = None, *, side: str = "right"
) -> TrialWindow:
    """The single support of ``side`` in a trial (``trial.single_support_window(side)``: the
    other foot's toe-off to its heel strike) as the interval of a configuration.

    The interval is given in % of the stance leg's gait cycle, which this defines on the
    trial's samples (linear in time, below 0 before the heel strike and above 100 after the
    cycle): 0 % at the leg's last heel strike before the window; 100 % at its next heel
    strike when the trial has it, else (bilateral symmetry) twice the time from the heel
    strike to the other foot's heel strike that ends the window, which is then at 50 %. A
    trial without a heel strike of the leg before the window keeps its trajectory's own
    cycle %.

    Args:
        trial: The trial.
        config: The configuration to place (its joints and trunk PD are kept, its
            ``stance_side`` becomes ``side``); default the paper's.
        side: The stance leg, ``"right"`` or ``"left"``.

    Returns:
        The window.

    Raises:
        DataError: The trial has no single support of ``side``.
        InputError: A bad argument, or a window outside 0–100 % of the trajectory's own
            cycle.
    """
    if not isinstance(trial, Trial):
        raise InputError(f"trial must be a humanbody Trial, got {type(trial).__name__}")
    one_of("side", side, SIDES)
    config = config or UnderactuatedConfig()
    if not isinstance(config, UnderactuatedConfig) or config.is_stride:
        raise InputError("config must be a single-support UnderactuatedConfig")
    start_s, end_s = trial.single_support_window(side)
    strikes = np.asarray(trial.events[side].heel_strike_s, dtype=float)
    before, after = strikes[strikes <= start_s], strikes[strikes > end_s]
    time_s = np.asarray(trial.time_s, dtype=float)
    if before.size:
        origin = float(before[-1])
        if after.size:
            duration, source = float(after[0]) - origin, "heel strikes"
        else:
            duration, source = 2.0 * (end_s - origin), "opposite heel strike at 50 %"
        pct = 100.0 * (time_s - origin) / duration
        trial = replace(trial, trajectory=replace(trial.trajectory, cycle_pct=pct))
    else:
        pct = np.asarray(trial.trajectory.cycle_pct, dtype=float)
        if np.any(np.diff(pct) <= 0.0):
            raise InputError(
                f"trial {trial.name!r} has no {side} heel strike before its single support"
                " and its trajectory's cycle % does not increase: no cycle to place it in"
            )
        origin = float(np.interp(0.0, pct, time_s))
        duration = float((time_s[-1] - time_s[0]) * 100.0 / (pct[-1] - pct[0]))
        source = "trajectory"
    start_pct = float(np.interp(start_s, time_s, pct))
    end_pct = float(np.interp(end_s, time_s, pct))
    if not (0.0 <= start_pct < end_pct <= 100.0):
        raise InputError(
            f"trial {trial.name!r}: the {side} single support {start_s:.3f}–{end_s:.3f} s is at"
            f" {start_pct:.1f}–{end_pct:.1f} % of the cycle ({source}); it must lie in 0–100 %"
        )
    own = config.contact_sides == (config.stance_side,)
    placed = replace(
        config,
        stance_side=side,
        start_pct=start_pct,
        end_pct=end_pct,
        contact_sides=None if own else config.contact_sides,
    )
    return TrialWindow(trial, placed, (start_s, end_s), origin, duration, source)
