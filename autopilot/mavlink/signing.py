"""MAVLink 2 message signing on the ground-station links (docs/security.md).

One secret key per vehicle (32 bytes, a key file of 64 hex digits, mode 0600), a
policy per link (:data:`POLICIES`), timestamps in 10 us units since 2015-01-01 that
never go back across restarts (kept in ``<key file>.timestamps``), replays rejected,
and counters per link that the vehicle reports (LINK_SECURITY_STATUS, STATUSTEXT).

pymavlink does the receiving: a link's parser holds the link's ``MAVLinkSigning``
(key, link id, timestamp, the streams' last timestamps), so the generated ``decode``
verifies. Outgoing frames are packed once for every link and signed per link by
:func:`mavkit.frames.sign_frame` (pymavlink's bytes, tested, without packing again). One
piece is our own,
:meth:`LinkSigning.check_signature`: pymavlink's records a stream's timestamp *before*
it checks the signature, so one forged frame with a far-future timestamp would lock
the real ground station out until that time, and it cannot tell a replay from a bad
signature. Ours verifies the signature first and counts the two apart.
"""

from __future__ import annotations

import hashlib
import hmac
import ipaddress
import json
import os
import time
from dataclasses import dataclass
from pathlib import Path

from mavkit.frames import sign_frame

from ..vehicle import SEVERITY_INFO, SEVERITY_WARNING, Event
from .dialect import mavlink as mav

POLICIES = ("require", "accept", "off")
POLICY_CODES = {"off": mav.LINK_SIGNING_POLICY_OFF, "accept": mav.LINK_SIGNING_POLICY_ACCEPT,
                "require": mav.LINK_SIGNING_POLICY_REQUIRE}
UNSIGNED_ALLOWED = frozenset({mav.MAVLINK_MSG_ID_RADIO_STATUS})
"""Accepted unsigned even on a ``require`` link: what the signing specification names (a
radio's own status, which the radio cannot sign)."""

KEY_BYTES = 32
MAX_TIMESTAMP = 2 ** 48 - 2 ** 32
"""Timestamps are 48 bits on the wire; a SETUP_SIGNING may not set ours closer to that."""
EPOCH_2015_S = 1420070400
NEW_STREAM_WINDOW = 6_000_000
"""A stream not seen before is accepted if its timestamp is at most one minute (10 us
units) behind ours, as the specification and pymavlink say."""
SAVE_PERIOD_S = 1.0
RESTART_MARGIN = 100_000
"""A restart starts at least this far (1 s) past the saved timestamp: the file is rewritten
every :data:`SAVE_PERIOD_S`, so the frames of the last second before a crash are covered."""
REPORT_PERIOD_S = 0.5
WARNING_PERIOD_S = 5.0
"""At most one STATUSTEXT about rejected frames per link in this much wall time."""


class SigningError(ValueError):
    """A key file that cannot be used (one line, for the command line)."""


def now_timestamp(wall_s: float | None = None) -> int:
    """The signing clock: 10 us units since 2015-01-01 00:00 UTC."""
    wall_s = time.time() if wall_s is None else wall_s
    return max(0, int((wall_s - EPOCH_2015_S) * 100_000))


def fingerprint(key: bytes) -> str:
    """A short public name of a key (the first 8 bytes of its SHA-256, hex), safe to print."""
    return hashlib.sha256(key).hexdigest()[:16]


def key_from_passphrase(passphrase: str) -> bytes:
    """SHA-256 of the passphrase: MAVProxy's ``signing setup`` and older QGroundControl."""
    return hashlib.sha256(passphrase.encode("utf-8")).digest()


def load_key(path: Path) -> bytes | None:
    """The key in ``path`` (64 hex digits), None if the file does not exist.
    SigningError if it is unreadable, malformed, or readable by other users."""
    path = Path(path)
    try:
        mode = path.stat().st_mode
    except FileNotFoundError:
        return None
    except OSError as exc:
        raise SigningError(f"cannot read signing key {path}: {exc.strerror}") from None
    if mode & 0o077:
        raise SigningError(f"signing key {path} is accessible by other users "
                           f"(mode {mode & 0o777:04o}): chmod 600 {path}")
    try:
        text = path.read_text(encoding="ascii").strip()
    except (OSError, UnicodeDecodeError) as exc:
        raise SigningError(f"cannot read signing key {path}: {getattr(exc, 'strerror', exc)}") from None
    try:
        key = bytes.fromhex(text)
    except ValueError:
        key = b""
    if len(key) != KEY_BYTES:
        raise SigningError(f"signing key {path} must hold {2 * KEY_BYTES} hex digits "
                           f"({KEY_BYTES} bytes), e.g. from `sectorpilot keys create`")
    return key


def check_policies(key_path: Path | None, policies) -> None:
    """SigningError unless ``policies`` (names or None for a default) can be had with
    ``key_path``: a policy other than off needs a key file, which must be usable if it
    exists."""
    if key_path is None:
        if any(p not in (None, "off") for p in policies):
            raise SigningError("a signing policy other than off needs --signing-key FILE "
                               "(create one with `sectorpilot keys create FILE`)")
    else:
        load_key(key_path)


def _write_private(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` atomically, readable by its owner only."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
    try:
        with os.fdopen(fd, "w", encoding="ascii") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def write_key(path: Path, key: bytes) -> None:
    """Store ``key`` in ``path`` as hex, mode 0600 (replacing the file atomically)."""
    if len(key) != KEY_BYTES:
        raise SigningError(f"a signing key is {KEY_BYTES} bytes, not {len(key)}")
    _write_private(path, key.hex() + "\n")


def timestamps_path(key_path: Path) -> Path:
    return Path(f"{key_path}.timestamps")


def is_loopback(host: str) -> bool:
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return host == "localhost"


@dataclass
class Counters:
    """Frames per outcome on one link, since the start (LINK_SECURITY_STATUS)."""

    signed_accepted: int = 0
    unsigned_accepted: int = 0
    unsigned_dropped: int = 0
    bad_signature: int = 0
    replayed: int = 0
    bad_crc: int = 0

    def rejected(self) -> int:
        return self.unsigned_dropped + self.bad_signature + self.replayed + self.bad_crc


class LinkSigning:
    """The signing side of one ground-station link: its policy, link id and counters, the
    ``MAVLinkSigning`` of its parser, and :meth:`sign` for its outgoing frames while
    :attr:`signs`."""

    def __init__(self, name: str, policy: str, link_id: int, bind_host: str,
                 sysid: int = 1, compid: int = 1, keys: "Signing | None" = None):
        if policy not in POLICIES:
            raise ValueError(f"signing policy must be one of {', '.join(POLICIES)}, not {policy!r}")
        self.name, self.policy, self.link_id = name, policy, link_id
        self.loopback = is_loopback(bind_host)
        self.keys = keys
        self.counters = Counters()
        self.signing = mav.MAVLinkSigning()
        self.signing.link_id = link_id
        self.signing.sign_outgoing = True
        self.signing.allow_unsigned_callback = self._allow_unsigned
        self._sysid, self._compid = sysid, compid
        self._rejected: str | None = None
        self._seq = 0
        self.signs = False
        self.rekey()

    @property
    def checks(self) -> bool:
        """True if incoming signatures are checked (policy accept or require)."""
        return self.policy != "off"

    @property
    def key(self) -> bytes | None:
        return self.keys.key if self.keys is not None else None

    def rekey(self) -> None:
        """Take the vehicle's current key (at start and after SETUP_SIGNING)."""
        key = self.key
        # no key yet: a random one nobody holds, so that every signature fails (counted)
        self.signing.secret_key = key if key is not None else os.urandom(KEY_BYTES)
        self.signs = self.checks and key is not None

    def sign(self, frame: bytes, crc_extra: int) -> bytes:
        """The signed copy of one of our unsigned frames, with this link's link id, its next
        timestamp and its own sequence number."""
        s = self.signing
        signed = sign_frame(frame, crc_extra, self._seq, s.secret_key, self.link_id, s.timestamp)
        s.timestamp += 1
        self._seq = (self._seq + 1) & 0xFF
        return signed

    def parser(self) -> "mav.MAVLink":
        """A robust pymavlink parser for this link's incoming datagrams."""
        if not self.checks:
            parser = mav.MAVLink(None)
        else:
            parser = _SigningParser(self)
        parser.robust_parsing = True
        return parser

    def advance_clock(self, timestamp: int) -> None:
        """Outgoing timestamps follow the wall clock (and never go back)."""
        if timestamp > self.signing.timestamp:
            self.signing.timestamp = timestamp

    # -- receive rules (called from pymavlink's decode) ------------------------------------------
    def check_signature(self, msgbuf: bytearray, src_system: int, src_component: int) -> bool:
        """A signed frame: the signature first, then the stream's timestamp."""
        signature = msgbuf[-6:]
        expected = hashlib.sha256(self.signing.secret_key + bytes(msgbuf[:-6])).digest()[:6]
        if not hmac.compare_digest(bytes(signature), expected):
            self._rejected = "bad_signature"
            return False
        timestamp = int.from_bytes(msgbuf[-12:-6], "little")
        stream = (msgbuf[-13], src_system, src_component)
        streams = self.signing.stream_timestamps
        last = streams.get(stream)
        if (timestamp <= last) if last is not None else (
                timestamp + NEW_STREAM_WINDOW < self.signing.timestamp):
            self._rejected = "replayed"
            return False
        streams[stream] = timestamp
        if timestamp > self.signing.timestamp:
            self.signing.timestamp = timestamp
        self.counters.signed_accepted += 1
        if self.keys is not None:
            self.keys.dirty = True
        return True

    def _allow_unsigned(self, mav_, msg_id: int) -> bool:
        """pymavlink's callback for every frame without a good signature."""
        reason, self._rejected = self._rejected, None
        if reason is not None:
            setattr(self.counters, reason, getattr(self.counters, reason) + 1)
            return False
        if self.policy == "accept" or msg_id in UNSIGNED_ALLOWED or (
                msg_id == mav.MAVLINK_MSG_ID_SETUP_SIGNING and self.key is None and self.loopback):
            self.counters.unsigned_accepted += 1
            return True
        self.counters.unsigned_dropped += 1
        return False

    def count_bad_data(self, reason: str) -> None:
        if "CRC" in reason:
            self.counters.bad_crc += 1

    def flags(self) -> int:
        return ((mav.LINK_SECURITY_FLAGS_KEY_SET if self.key is not None else 0)
                | (mav.LINK_SECURITY_FLAGS_SIGNING_OUTGOING if self.signs else 0)
                | (0 if self.loopback else mav.LINK_SECURITY_FLAGS_EXPOSED))

    def describe(self) -> str:
        if self.policy == "off":
            return "signing off"
        return f"signing {self.policy}" + ("" if self.key is not None else " (no key yet)")


class _SigningParser(mav.MAVLink):
    """pymavlink's parser with :meth:`LinkSigning.check_signature` as its signature check."""

    def __init__(self, link: LinkSigning):
        super().__init__(None)
        self.signing = link.signing
        self.check_signature = link.check_signature


class Signing:
    """The vehicle's key, its persisted timestamps and the links' signing state.

    ``key_path`` None: no key file (every policy must then be ``off``). A key file that
    does not exist yet leaves the vehicle without a key until SETUP_SIGNING installs one
    (written to that file).
    """

    def __init__(self, key_path: Path | None, wall_s=time.time):
        self.key_path = Path(key_path) if key_path is not None else None
        self.key = load_key(self.key_path) if self.key_path is not None else None
        self.links: list[LinkSigning] = []
        self.events: list[Event] = []
        self.dirty = False
        self._wall_s = wall_s
        self._saved_s = 0.0
        self._reported_s = 0.0
        self._warned: dict[str, tuple[float, int]] = {}
        self._restored = self._load_timestamps()

    @property
    def saved_timestamp(self) -> int:
        """The timestamp saved by the last run (0: none)."""
        return self._restored.get("timestamp", 0)

    def link(self, name: str, policy: str, bind_host: str, sysid: int, compid: int) -> LinkSigning:
        """The signing state of the next link (link ids 0, 1, 2, ... in order)."""
        if self.key_path is None:
            check_policies(None, [policy])
        link = LinkSigning(name, policy, len(self.links), bind_host, sysid, compid, keys=self)
        streams, timestamp = self._restored.get(name, {}), self.saved_timestamp
        link.signing.stream_timestamps.update(streams)
        link.advance_clock(max(now_timestamp(self._wall_s()), timestamp + RESTART_MARGIN if timestamp else 0))
        self.links.append(link)
        return link

    # -- persistence --------------------------------------------------------------------------------
    def _load_timestamps(self) -> dict:
        if self.key_path is None:
            return {}
        path = timestamps_path(self.key_path)
        try:
            data = json.loads(path.read_text(encoding="ascii"))
            restored = {"timestamp": int(data["timestamp"])}
            for name, streams in data.get("streams", {}).items():
                restored[name] = {tuple(int(v) for v in k.split(",")): int(t) for k, t in streams.items()}
            return restored
        except FileNotFoundError:
            return {}
        except (OSError, ValueError, KeyError, TypeError, AttributeError) as exc:
            raise SigningError(f"cannot read signing timestamps {path}: {exc} "
                               "(delete the file only if the key is replaced too)") from None

    def save(self) -> None:
        """Write the timestamps (ours and every stream's) next to the key file."""
        if self.key_path is None or self.key is None:
            return
        data = {"timestamp": max((link.signing.timestamp for link in self.links), default=0),
                "streams": {link.name: {",".join(map(str, k)): t
                                        for k, t in link.signing.stream_timestamps.items()}
                            for link in self.links}}
        try:
            _write_private(timestamps_path(self.key_path), json.dumps(data) + "\n")
        except OSError as exc:
            self.events.append(Event(SEVERITY_WARNING, f"Signing: cannot save timestamps: {exc.strerror}"))
        self.dirty = False

    def tick(self, now_s: float) -> None:
        """Wall-clock housekeeping: outgoing timestamps follow the clock; the timestamps are
        saved every :data:`SAVE_PERIOD_S`."""
        timestamp = now_timestamp(self._wall_s())
        for link in self.links:
            if link.signs:
                if link.signing.timestamp < timestamp:
                    link.signing.timestamp = timestamp
                self.dirty = True
        if self.dirty and now_s - self._saved_s >= SAVE_PERIOD_S:
            self._saved_s = now_s
            self.save()

    # -- SETUP_SIGNING ------------------------------------------------------------------------------
    def setup(self, link: LinkSigning, msg) -> None:
        """SETUP_SIGNING (256) received on ``link``: install its key if the link may.

        Allowed on a link whose policy is accept or require, with a key file to keep the
        key in, and either signed with the current key (rotation by someone who holds it)
        or, while the vehicle has no key yet, on a link bound to loopback (provisioning
        from this machine). A key of zeros (the specification's "disable") is refused:
        the policies are the command line's.
        """
        refused = self._setup_refusal(link, msg)
        if refused:
            self.events.append(Event(SEVERITY_WARNING, f"SETUP_SIGNING refused: {refused}"))
            return
        key = bytes(msg.secret_key)
        try:
            write_key(self.key_path, key)
        except OSError as exc:
            self.events.append(Event(SEVERITY_WARNING, f"SETUP_SIGNING refused: cannot write "
                                     f"{self.key_path.name}: {exc.strerror}"))
            return
        self.key = key
        for each in self.links:
            each.rekey()
            each.advance_clock(int(msg.initial_timestamp))
        self.save()
        self.events.append(Event(SEVERITY_INFO, f"Signing key {fingerprint(key)} installed"))

    def _setup_refusal(self, link: LinkSigning, msg) -> str | None:
        if getattr(msg, "target_system", 0) not in (0, link._sysid):
            return "for another system"
        if not link.checks:
            return f"signing is off on link {link.name}"
        if self.key_path is None:
            return "no --signing-key file to keep the key in"
        key = bytes(msg.secret_key)
        if len(key) != KEY_BYTES or not any(key):
            return "a key of zeros would disable signing (restart with the policy off instead)"
        if not 0 <= msg.initial_timestamp < MAX_TIMESTAMP:
            return "initial timestamp beyond 48 bits"
        if msg.get_signed():
            return None
        if self.key is not None:
            return "not signed with the current key"
        if not link.loopback:
            return f"link {link.name} is reachable from other machines; install the first key from this machine"
        return None

    # -- reports ----------------------------------------------------------------------------------
    def take_events(self) -> list[Event]:
        events, self.events = self.events, []
        return events

    def report(self, now_s: float, time_boot_ms: int) -> list:
        """LINK_SECURITY_STATUS of every link every :data:`REPORT_PERIOD_S`, and a
        STATUSTEXT warning per link that rejected frames, at most once per
        :data:`WARNING_PERIOD_S`."""
        if now_s - self._reported_s < REPORT_PERIOD_S:
            return []
        self._reported_s = now_s
        messages = []
        for link in self.links:
            c = link.counters
            messages.append(mav.MAVLink_link_security_status_message(
                time_boot_ms & 0xFFFFFFFF, link.link_id, link.name.encode()[:10],
                POLICY_CODES[link.policy], link.flags(), *(v & 0xFFFFFFFF for v in (
                    c.signed_accepted, c.unsigned_accepted, c.unsigned_dropped, c.bad_signature,
                    c.replayed, c.bad_crc))))
            warned_s, warned_total = self._warned.get(link.name, (-WARNING_PERIOD_S, 0))
            total = c.rejected()
            if total > warned_total and now_s - warned_s >= WARNING_PERIOD_S:
                self._warned[link.name] = (now_s, total)
                n = total - warned_total
                self.events.append(Event(SEVERITY_WARNING, (
                    f"Link {link.name}: {n} frame{'s' if n != 1 else ''} rejected (totals: bad "
                    f"signature {c.bad_signature}, replay {c.replayed}, unsigned {c.unsigned_dropped}, "
                    f"bad CRC {c.bad_crc})")))
        return messages

    def close(self) -> None:
        if self.dirty:
            self.save()
