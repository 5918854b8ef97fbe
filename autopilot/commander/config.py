"""The commander's constants, named after the PX4 parameters they stand for.

Field names are the ``target`` of the parameters in ``autopilot.params.definitions``
(``ParamStore.build(CommanderConfig)``); defaults are PX4's.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True, slots=True)
class CommanderConfig:
    dl_loss_t_s: float = 10.0           # COM_DL_LOSS_T
    dll_act: int = 0                    # NAV_DLL_ACT: 0 disabled, 1 hold, 2 return, 3 land, 5 terminate, 6 disarm
    dll_except: int = 0                 # COM_DLL_EXCEPT: bit 0 mission, 1 auto modes, 2 offboard
    offboard_loss_s: float = 1.0        # COM_OF_LOSS_T
    obl_rc_act: int = 0                 # COM_OBL_RC_ACT: 0 position .. 7 disarm
    rc_loss_t_s: float = 0.5            # COM_RC_LOSS_T
    rcl_act: int = 2                    # NAV_RCL_ACT: 1 hold, 2 return, 3 land, 5 terminate, 6 disarm, 7 hold (no failsafe)
    rcl_except: int = 0                 # COM_RCL_EXCEPT
    rc_in_mode: int = 1                 # COM_RC_IN_MODE: 4 disables manual control (no RC loss)
    bat_low_thr: float = 0.15           # BAT_LOW_THR
    bat_crit_thr: float = 0.07          # BAT_CRIT_THR
    bat_emergen_thr: float = 0.05       # BAT_EMERGEN_THR
    low_bat_act: int = 0                # COM_LOW_BAT_ACT: 0 warning, 2 land, 3 return at critical / land at emergency
    fail_act_t_s: float = 5.0           # COM_FAIL_ACT_T
    spoolup_time_s: float = 1.0         # COM_SPOOLUP_TIME (battery unhealthy just after arming: disarm)
    gf_action: int = 2                  # GF_ACTION: 0 none, 1 warning, 2 hold, 3 return, 4 terminate, 5 land
    pos_fs_delay_s: float = 1.0         # COM_POS_FS_DELAY: position invalid this long -> failsafe
    sec_fs_act: int = 0                 # SEC_FS_ACT: 0 off, 1 warning, 2 hold, 3 land
    sec_fs_t_s: float = 5.0             # SEC_FS_T: a loop violated (windowed) this long -> SEC_FS_ACT
    failure_injection: int = 0          # SYS_FAILURE_EN

    @classmethod
    def field_names(cls) -> frozenset[str]:
        return frozenset(cls.__dataclass_fields__)
