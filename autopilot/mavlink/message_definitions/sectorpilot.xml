<?xml version="1.0"?>
<!--
  sectorpilot private MAVLink dialect: the online sector-stability monitor.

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
