"""The constants the control law is built from: airframe, gains, conditioning."""

from __future__ import annotations

from dataclasses import dataclass, fields, replace

from airframes import G_M_S2, Airframe


@dataclass(frozen=True, slots=True)
class ControllerConfig:
    """Airframe constants (Table I), gains (Table II) and conditioning limits."""

    m_kg: float
    I_b_kg_m2: tuple[float, float, float]     # inertia diagonal
    delta_m: float
    Kt_m: float
    tau_s: float
    Tmax_N: float
    Ts_s: float
    k_yw: float             # 1/s
    k_eta: float            # N m s/rad
    k_vI: float             # N s/m
    k_zeta: float           # 1/s
    v_max_m_s: float        # setpoint rate limit
    w_f_rad_s: float        # position setpoint filter natural frequency
    w_f_yaw_rad_s: float    # yaw setpoint filter natural frequency
    lead_T_s: float         # lead compensator pole, T < tau
    tilt_max_rad: float     # sigma_c limit on phi_set and theta_set
    lead_enabled: bool = True   # off only for a plant without rotor lag
    g_m_s2: float = G_M_S2

    @classmethod
    def from_airframe(cls, airframe: Airframe, **overrides: float) -> "ControllerConfig":
        p, c = airframe.physical, airframe.control
        base = cls(
            m_kg=p.m_kg, I_b_kg_m2=p.I_b_kg_m2, delta_m=p.delta_m, Kt_m=p.Kt_m,
            tau_s=p.tau_s, Tmax_N=p.Tmax_N, Ts_s=c.Ts_s,
            k_yw=c.k_yw, k_eta=c.k_eta, k_vI=c.k_vI, k_zeta=c.k_zeta,
            v_max_m_s=c.v_max_m_s, w_f_rad_s=c.w_f_rad_s, w_f_yaw_rad_s=c.w_f_rad_s,
            lead_T_s=c.lead_T_s, tilt_max_rad=c.tilt_max_rad,
        )
        return replace(base, **overrides)

    def with_values(self, **values: float) -> "ControllerConfig":
        """A copy with some fields changed (unknown names raise TypeError)."""
        return replace(self, **values)

    @staticmethod
    def field_names() -> tuple[str, ...]:
        return tuple(f.name for f in fields(ControllerConfig))

    @property
    def hover_thrust_N(self) -> float:
        return self.m_kg * self.g_m_s2
