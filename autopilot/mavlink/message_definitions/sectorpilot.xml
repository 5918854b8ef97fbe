<?xml version="1.0"?>
<!--
  sectorpilot private MAVLink dialect: the online sector-stability monitor, and the
  failsafe state with the injected failures.

  Source of truth for the generated module autopilot/mavlink/dialect/sectorpilot.py;
  regenerate it with `python tools/gen_dialect.py` after any change here.

  Message ids: MAVLink has no "private" range ("for private dialects, you can use
  whatever range you like", MAVLink devguide). This project reserves 62000-62099:
  unallocated in all.xml, >= 256 (MAVLink 2 only) and < 65536, because
  MESSAGE_INTERVAL.message_id is a uint16_t. Do not move outside that range.

  Compatibility: new fields go after an <extensions/> tag only. Changing, renaming
  or reordering existing fields changes CRC_EXTRA and breaks every deployed receiver.

  development.xml, common.xml, standard.xml and minimal.xml next to this file are pinned copies from
  pymavlink 2.4.50 (see README.md); mavgen resolves <include> relative to this file.
-->
<mavlink>
  <include>development.xml</include>
  <enums>
    <enum name="SECTOR_LOOP">
      <description>Nested control loop (Table II of Kottenstette and Porter) whose sector-stability condition (Corollary 1) is reported. x is the plant input (the loop controller's output) and y the measured plant output, taken relative to its value when the monitor started (y(0) = 0).</description>
      <entry value="0" name="SECTOR_LOOP_ANGULAR_MOMENTUM">
        <description>Innermost loop, gain k_yw. x = commanded torque Gamma_c = k_yw (k_eta e_eta - y_w) [N.m]; y = body angular momentum y_w = I_b w [kg.m^2/s]. So a is in s, k and bound in 1/s.</description>
      </entry>
      <entry value="1" name="SECTOR_LOOP_ATTITUDE">
        <description>Attitude loop, gain k_eta. x = k_eta e_eta (angular momentum demand) [kg.m^2/s]; y = Euler angles eta [rad].</description>
      </entry>
      <entry value="2" name="SECTOR_LOOP_VELOCITY">
        <description>Inertial velocity loop, gain k_vI. x = k_vI e_v; y = inertial velocity v_I [m/s].</description>
      </entry>
      <entry value="3" name="SECTOR_LOOP_POSITION">
        <description>Outermost loop, gain k_zeta. x = k_zeta e_zeta; y = position relative to the start zeta - zeta(0) [m].</description>
      </entry>
    </enum>
    <enum name="SECTOR_STATUS">
      <description>Verdict of Corollary 1 for one loop, from the cumulative sector estimate a and the loop gain k: l2-stable if a &gt;= 0 (any k &gt; 0), or if a &lt; 0 and 0 &lt; k &lt; -1/a. The condition is sufficient, not necessary.</description>
      <entry value="0" name="SECTOR_STATUS_INSUFFICIENT_EXCITATION">
        <description>Input energy ||x_T||^2 has not exceeded the threshold eps_min yet: a is not computed (NaN), no verdict.</description>
      </entry>
      <entry value="1" name="SECTOR_STATUS_SATISFIED">
        <description>Corollary 1 holds: k &gt; 0 and either a &gt;= 0, or a &lt; 0 and k &lt; -1/a (equivalently margin = -k*a &lt; 1).</description>
      </entry>
      <entry value="2" name="SECTOR_STATUS_VIOLATED">
        <description>Corollary 1 does not hold: a &lt; 0 and k &gt;= -1/a (margin &gt;= 1), or k &lt;= 0. Being a sufficient condition, a violation does not by itself mean the loop is unstable.</description>
      </entry>
      <entry value="3" name="SECTOR_STATUS_IDLE">
        <description>The loop is not running: the vehicle is disarmed, or the flight mode does not close this loop. The estimate takes no new samples; a, bound, margin and input_energy are those of the last run (NaN if there was none). Sent so that a ground station connected on the ground sees the dialect.</description>
      </entry>
    </enum>
    <enum name="LINK_SIGNING_POLICY">
      <description>What a ground-station link of the vehicle does with MAVLink 2 signatures (docs/security.md).</description>
      <entry value="0" name="LINK_SIGNING_POLICY_OFF">
        <description>No signing on this link: frames are accepted signed or unsigned without checking the signature, and sent unsigned.</description>
      </entry>
      <entry value="1" name="LINK_SIGNING_POLICY_ACCEPT">
        <description>Signed frames are checked (a bad signature or a replayed timestamp is dropped); unsigned frames are accepted. Outgoing frames are signed once a key is in force.</description>
      </entry>
      <entry value="2" name="LINK_SIGNING_POLICY_REQUIRE">
        <description>Only frames signed with the vehicle's key are accepted, except RADIO_STATUS (which the signing specification allows unsigned). Outgoing frames are signed.</description>
      </entry>
    </enum>
    <enum name="LINK_SECURITY_FLAGS" bitmask="true">
      <description>State of one ground-station link, in LINK_SECURITY_STATUS.</description>
      <entry value="1" name="LINK_SECURITY_FLAGS_KEY_SET">
        <description>A signing key is in force (from the key file or installed with SETUP_SIGNING).</description>
      </entry>
      <entry value="2" name="LINK_SECURITY_FLAGS_SIGNING_OUTGOING">
        <description>The vehicle signs the frames it sends on this link.</description>
      </entry>
      <entry value="4" name="LINK_SECURITY_FLAGS_EXPOSED">
        <description>The link's socket is bound to an address other machines can reach (not loopback).</description>
      </entry>
    </enum>
    <enum name="FAILSAFE_ACTION">
      <description>What the failsafe state machine does (PX4's FailsafeBase::Action, the same order: a larger value takes precedence).</description>
      <entry value="0" name="FAILSAFE_ACTION_NONE"><description>No failsafe.</description></entry>
      <entry value="1" name="FAILSAFE_ACTION_WARN"><description>A warning only; the user's mode is flown.</description></entry>
      <entry value="2" name="FAILSAFE_ACTION_FALLBACK_POSCTRL"><description>Fall back to Position mode.</description></entry>
      <entry value="3" name="FAILSAFE_ACTION_FALLBACK_ALTCTRL"><description>Fall back to Altitude mode (not flown by this vehicle: never selected).</description></entry>
      <entry value="4" name="FAILSAFE_ACTION_FALLBACK_STABILIZED"><description>Fall back to Stabilized mode (not flown by this vehicle: never selected).</description></entry>
      <entry value="5" name="FAILSAFE_ACTION_HOLD"><description>Hold (also the COM_FAIL_ACT_T wait before a later action, see delayed_action).</description></entry>
      <entry value="6" name="FAILSAFE_ACTION_RTL"><description>Return to launch.</description></entry>
      <entry value="7" name="FAILSAFE_ACTION_LAND"><description>Land where the vehicle is.</description></entry>
      <entry value="8" name="FAILSAFE_ACTION_DESCEND"><description>Descend without a horizontal position (level, at MPC_LAND_SPEED).</description></entry>
      <entry value="9" name="FAILSAFE_ACTION_DISARM"><description>Disarm.</description></entry>
      <entry value="10" name="FAILSAFE_ACTION_TERMINATE"><description>Flight termination: motors off, until the simulation restarts.</description></entry>
    </enum>
    <enum name="FAILSAFE_CAUSE">
      <description>Why the selected failsafe action is active: PX4's causes (0-6) and this vehicle's own.</description>
      <entry value="0" name="FAILSAFE_CAUSE_GENERIC"><description>No specific cause (e.g. a mode that cannot run any more).</description></entry>
      <entry value="1" name="FAILSAFE_CAUSE_MANUAL_CONTROL_LOSS"><description>Manual control (RC) lost: NAV_RCL_ACT.</description></entry>
      <entry value="2" name="FAILSAFE_CAUSE_GCS_CONNECTION_LOSS"><description>Ground-station connection lost: NAV_DLL_ACT.</description></entry>
      <entry value="3" name="FAILSAFE_CAUSE_BATTERY_LOW"><description>Battery below BAT_LOW_THR.</description></entry>
      <entry value="4" name="FAILSAFE_CAUSE_BATTERY_CRITICAL"><description>Battery below BAT_CRIT_THR: COM_LOW_BAT_ACT.</description></entry>
      <entry value="5" name="FAILSAFE_CAUSE_BATTERY_EMERGENCY"><description>Battery below BAT_EMERGEN_THR: COM_LOW_BAT_ACT.</description></entry>
      <entry value="6" name="FAILSAFE_CAUSE_REMAINING_FLIGHT_TIME_LOW"><description>Remaining flight time low (not raised by this vehicle).</description></entry>
      <entry value="7" name="FAILSAFE_CAUSE_OFFBOARD_LOSS"><description>Offboard setpoints lost: COM_OBL_RC_ACT.</description></entry>
      <entry value="8" name="FAILSAFE_CAUSE_GEOFENCE_BREACH"><description>Geofence breached: GF_ACTION.</description></entry>
      <entry value="9" name="FAILSAFE_CAUSE_POSITION_LOSS"><description>Position lost (COM_POS_FS_DELAY).</description></entry>
      <entry value="10" name="FAILSAFE_CAUSE_BATTERY_UNHEALTHY"><description>Battery not reported for 5 s.</description></entry>
      <entry value="11" name="FAILSAFE_CAUSE_SECTOR_STABILITY"><description>A loop violated Corollary 1 on its windowed coefficient for SEC_FS_T: SEC_FS_ACT.</description></entry>
    </enum>
    <enum name="FAILSAFE_CONDITION" bitmask="true">
      <description>Failsafe conditions that hold now (whether or not their action is enabled).</description>
      <entry value="1" name="FAILSAFE_CONDITION_GCS_LOST"><description>No GCS heartbeat for COM_DL_LOSS_T (after one was seen).</description></entry>
      <entry value="2" name="FAILSAFE_CONDITION_OFFBOARD_LOST"><description>In Offboard (the user's mode) without a setpoint for COM_OF_LOSS_T.</description></entry>
      <entry value="4" name="FAILSAFE_CONDITION_MANUAL_CONTROL_LOST"><description>Manual control input lost for COM_RC_LOSS_T (after it was seen).</description></entry>
      <entry value="8" name="FAILSAFE_CONDITION_BATTERY_LOW"><description>Battery warning low.</description></entry>
      <entry value="16" name="FAILSAFE_CONDITION_BATTERY_CRITICAL"><description>Battery warning critical.</description></entry>
      <entry value="32" name="FAILSAFE_CONDITION_BATTERY_EMERGENCY"><description>Battery warning emergency.</description></entry>
      <entry value="64" name="FAILSAFE_CONDITION_BATTERY_UNHEALTHY"><description>Battery not reported for 5 s.</description></entry>
      <entry value="128" name="FAILSAFE_CONDITION_GEOFENCE_BREACHED"><description>Outside the geofence.</description></entry>
      <entry value="256" name="FAILSAFE_CONDITION_POSITION_INVALID"><description>Horizontal position or velocity invalid for COM_POS_FS_DELAY.</description></entry>
      <entry value="512" name="FAILSAFE_CONDITION_ALTITUDE_INVALID"><description>Altitude invalid for COM_POS_FS_DELAY.</description></entry>
      <entry value="1024" name="FAILSAFE_CONDITION_ATTITUDE_INVALID"><description>Attitude or body rates invalid.</description></entry>
      <entry value="2048" name="FAILSAFE_CONDITION_SECTOR_VIOLATED"><description>A loop violated Corollary 1 on its windowed coefficient for SEC_FS_T.</description></entry>
    </enum>
    <enum name="MAV_CMD">
      <description>Commands of the sectorpilot dialect (ids 62000-62099, reserved like the message ids; command ids are a separate space).</description>
      <entry value="62000" name="MAV_CMD_SECTORPILOT_RESET" hasLocation="false" isDestination="false">
        <description>Reset the simulated vehicle without restarting it (docs/sitl.md, Reset): a disarmed vehicle is put at rest on the ground at the pose (rotors stopped, wind and gust afresh, injected failures cleared, battery full) and the autopilot clears its controller, sector monitor, navigator, mission, geofence, rally points, failsafe state and home, and sends every telemetry stream at its boot rate again. Parameters stay unless param5 is 1. Simulation time goes on (never backwards). Refused (DENIED, with a STATUSTEXT) while armed. Answered MAV_RESULT_IN_PROGRESS at once, then ACCEPTED once the simulator has reset (or FAILED), followed by the STATUSTEXT "Reset: ...".</description>
        <param index="1" label="North" units="m">North of the local NED origin (NaN: 0).</param>
        <param index="2" label="East" units="m">East of the local NED origin (NaN: 0).</param>
        <param index="3" label="Down" units="m">Down: must be 0 (the ground; NaN: 0).</param>
        <param index="4" label="Yaw" units="deg">Heading, clockwise from north (NaN: 0).</param>
        <param index="5" label="Restore parameters" minValue="0" maxValue="1" increment="1">1: every parameter back to its value at start as well (the defaults and the command line's); 0 or NaN: the parameters stay. The autopilot's only (the simulator ignores it).</param>
        <param index="6" reserved="true" default="0"/>
        <param index="7" reserved="true" default="0"/>
      </entry>
    </enum>
  </enums>
  <messages>
    <message id="62000" name="SECTOR_STABILITY_STATUS">
      <description>Online sector-stability estimate for one nested control loop (one message per loop; loop is the instance field). a(T) = &lt;y,x&gt;_T / ||x_T||^2 = sum_i y(i)^T x(i) / sum_i x(i)^T x(i) (paper eq. 18, sums over control samples from the monitor start) and the Corollary 1 test of the loop gain k against it. Units of k, a, bound and input_energy depend on the loop: see SECTOR_LOOP (a is in units of y per unit of x, k and bound in units of x per unit of y).</description>
      <field type="uint32_t" name="time_boot_ms" units="ms">Timestamp (time since system boot) of the last control sample included in the estimate.</field>
      <field type="uint8_t" name="loop" enum="SECTOR_LOOP" instance="true">Control loop this report is for.</field>
      <field type="float" name="k">Loop gain k under test [units of x per unit of y, e.g. 1/s for SECTOR_LOOP_ANGULAR_MOMENTUM].</field>
      <field type="float" name="a">Cumulative sector estimate a = &lt;y,x&gt;_T / ||x_T||^2 (eq. 18) since the monitor started [units of y per unit of x, e.g. s for SECTOR_LOOP_ANGULAR_MOMENTUM]. NaN while not excited (status SECTOR_STATUS_INSUFFICIENT_EXCITATION).</field>
      <field type="float" name="bound">Upper bound on the gain from Corollary 1, -1/a [same units as k]. NaN when a &gt;= 0 (no finite bound: any k &gt; 0 satisfies Corollary 1) or when a is unknown.</field>
      <field type="float" name="margin">Normalised gain -k*a [dimensionless]. Below 1 means Corollary 1 satisfied (for k &gt; 0), 1 or more means violated; zero or negative when a &gt;= 0. NaN when a is unknown.</field>
      <field type="float" name="input_energy">Cumulative input energy ||x_T||^2 = sum_i x(i)^T x(i) since the monitor started [square of the units of x, e.g. (N.m)^2 for SECTOR_LOOP_ANGULAR_MOMENTUM]. a is computed once this exceeds eps_min.</field>
      <field type="float" name="a_windowed">Exponentially forgetting estimate of a (both sums decayed with the monitor's window time constant), for watching recent behaviour [same units as a]. NaN while its own windowed input energy is below eps_min. Informational only: status is always decided from the cumulative a.</field>
      <field type="uint8_t" name="status" enum="SECTOR_STATUS">Verdict of Corollary 1 for k and the cumulative a.</field>
    </message>
    <message id="62001" name="FAILSAFE_STATUS">
      <description>The failsafe state machine and the injected failures (MAV_CMD_INJECT_FAILURE) in force. Sent at 1 Hz and at once on every change. The mode flown is HEARTBEAT.custom_mode; the user's mode (which a failsafe overrides) is CURRENT_MODE.intended_custom_mode and user_custom_mode here.</description>
      <field type="uint32_t" name="time_boot_ms" units="ms">Timestamp (time since system boot, simulation time).</field>
      <field type="uint8_t" name="action" enum="FAILSAFE_ACTION">The action in force (NONE: no failsafe; during the COM_FAIL_ACT_T wait HOLD, with the coming action in delayed_action).</field>
      <field type="uint8_t" name="delayed_action" enum="FAILSAFE_ACTION">The action that follows the COM_FAIL_ACT_T Hold (NONE when there is no wait).</field>
      <field type="float" name="delay" units="s">Time left of the COM_FAIL_ACT_T Hold. NaN when there is no wait.</field>
      <field type="uint8_t" name="cause" enum="FAILSAFE_CAUSE">Why the action is active.</field>
      <field type="uint32_t" name="conditions" enum="FAILSAFE_CONDITION" display="bitmask">The conditions that hold now.</field>
      <field type="uint32_t" name="user_custom_mode">The user's mode (PX4 custom_mode layout), which a failsafe overrides.</field>
      <field type="uint8_t" name="user_takeover">1 if the user took over from a failsafe by a mode change (the failsafe's conditions still hold).</field>
      <field type="uint8_t" name="failure_count">Number of injected failures in force (the arrays hold the first 8).</field>
      <field type="uint8_t[8]" name="failure_unit" enum="FAILURE_UNIT">Injected failures: the unit (entries after failure_count are 0).</field>
      <field type="uint8_t[8]" name="failure_type" enum="FAILURE_TYPE">Injected failures: the failure type.</field>
      <field type="uint8_t[8]" name="failure_instance">Injected failures: the instance (0 = all, else 1-based).</field>
    </message>
    <message id="62002" name="LINK_SECURITY_STATUS">
      <description>Signing policy and counters of one ground-station link of the vehicle (one message per link; link_id is the instance field), sent together twice a second of wall time on every link. The counters count frames since the vehicle started; a frame is counted once, under the first check it fails (CRC, then signature, then timestamp).</description>
      <field type="uint32_t" name="time_boot_ms" units="ms">Timestamp (time since system boot).</field>
      <field type="uint8_t" name="link_id" instance="true">The link's MAVLink 2 signing link id (the one the vehicle signs its frames on this link with).</field>
      <field type="char[10]" name="link_name">The link's name on the vehicle's command line (gcs, api, extra0, ...).</field>
      <field type="uint8_t" name="policy" enum="LINK_SIGNING_POLICY">Signing policy of the link.</field>
      <field type="uint8_t" name="flags" enum="LINK_SECURITY_FLAGS" display="bitmask">Link state.</field>
      <field type="uint32_t" name="signed_accepted">Frames accepted with a good signature and a fresh timestamp.</field>
      <field type="uint32_t" name="unsigned_accepted">Unsigned frames accepted (policy accept, or a frame the specification allows unsigned).</field>
      <field type="uint32_t" name="unsigned_dropped">Unsigned frames dropped (policy require).</field>
      <field type="uint32_t" name="bad_signature">Signed frames dropped because the signature does not verify with the vehicle's key (another key, a forged or altered frame).</field>
      <field type="uint32_t" name="replayed">Signed frames with a good signature dropped because their timestamp is not newer than the last one of the same stream (system, component, link id), or more than one minute behind the vehicle's clock for a new stream: replays.</field>
      <field type="uint32_t" name="bad_crc">Frames of known messages dropped because their CRC does not match.</field>
    </message>
  </messages>
</mavlink>
