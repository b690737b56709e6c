"""The XBee settings the firmware and the host expect, per role (vehicle / laptop) and radio
firmware (ZigBee / 802.15.4), and the comparison of a module's values with them. Used by
`rfv xbee setup` (writes them) and `rfv xbee check` (reads them back); docs/host.md, "XBee setup".

Facts taken from one place each: the vehicle's baud rate and API mode from the firmware's default
configuration (rfv_config radio_baud, xbee_mode), the laptop's baud rate from the host's
DEFAULT_BAUD; the XBee parameter meanings from Digi's S2C user guides (BD 8 = 230400 baud,
AP 1/2 = API mode without/with escapes, D7 1 = CTS flow control on DIO7, CE 1 = coordinator,
MY 0xFFFF = 64-bit source addressing on 802.15.4, MM 2 = 802.15.4 MAC with ACKs).
"""

from __future__ import annotations

from dataclasses import dataclass

from rfv.errors import RfvError

ROLES = ("vehicle", "laptop")
PROTOCOLS = ("zigbee", "802.15.4")
NODE_ID = {"vehicle": "RFV-VEHICLE", "laptop": "RFV-LAPTOP"}
PAN_ID = 0x5246  # "RF"
CHANNEL = 0x0C  # 802.15.4 channel 12 (2410 MHz)
BD_OF_BAUD = {1200: 0, 2400: 1, 4800: 2, 9600: 3, 19200: 4, 38400: 5, 57600: 6, 115200: 7, 230400: 8}
BAUD_OF_BD = {v: k for k, v in BD_OF_BAUD.items()}


@dataclass(frozen=True)
class Setting:
    name: str  # AT command
    value: int | str  # what is written
    why: str
    accept: tuple = ()  # other values that are also right (check only)

    def ok(self, got: int | str | None) -> bool:
        return got == self.value or got in self.accept

    def encoded(self) -> bytes:
        if isinstance(self.value, str):
            return self.value.encode("ascii")
        v = int(self.value)
        return v.to_bytes(max(1, (v.bit_length() + 7) // 8), "big")


def firmware_link() -> dict:
    """radio_baud, xbee_mode and xbee_dest_addr of the firmware's default configuration."""
    from rfv.firmware.core import default_config

    c = default_config()
    return {"radio_baud": int(c.radio_baud), "xbee_mode": int(c.xbee_mode), "xbee_dest_addr": int(c.xbee_dest_addr)}


def expected(role: str, protocol: str, link: dict, host_baud: int, dest: int | None = None,
             pan: int = PAN_ID, channel: int = CHANNEL) -> list[Setting]:
    """The settings of one module, in the order they are written."""
    if role not in ROLES:
        raise RfvError(f"role must be one of {', '.join(ROLES)}, got {role!r}")
    if protocol not in PROTOCOLS:
        raise RfvError(f"protocol must be one of {', '.join(PROTOCOLS)}, got {protocol!r}")
    vehicle = role == "vehicle"
    baud = link["radio_baud"] if vehicle else host_baud
    if baud not in BD_OF_BAUD:
        raise RfvError(f"{baud} baud has no XBee BD value (one of {', '.join(map(str, BD_OF_BAUD))})")
    if vehicle:
        if link["xbee_mode"] == 0:
            # digi-xbee talks API frames only, and the batch link wants API mode: the firmware's
            # configuration then needs xbee_mode 1 (its default streams single frames, transparent)
            ap = Setting("AP", 1, "API mode 1: set the firmware's xbee_mode = 1 and link_rf_payload = NP "
                                  "(its default is transparent, one frame per period)")
        else:
            ap = Setting("AP", link["xbee_mode"], f"firmware xbee_mode {link['xbee_mode']}")
    else:
        ap = Setting("AP", 1, "host reads API receive frames (AP 2 is read as well)", accept=(2,))
    out = [Setting("NI", NODE_ID[role], "node identifier: tells rfv xbee check the role"),
           Setting("ID", pan, "PAN ID shared by both modules"),
           Setting("EE", 0, "no encryption (NP: 84 B ZigBee, 100 B 802.15.4 of RF data per packet)"),
           Setting("D7", 1, "CTS flow control on DIO7 (vehicle: to the NUCLEO's PD3, USART2_CTS)")]
    if protocol == "zigbee":
        out += [Setting("CE", 0 if vehicle else 1, "router" if vehicle else "coordinator (forms the network)"),
                Setting("SM", 0, "no sleep")]
        if vehicle:
            out += [Setting("JV", 1, "router verifies the coordinator's channel at power-up"),
                    Setting("DH", link["xbee_dest_addr"] >> 32, "destination high: the coordinator (laptop)"),
                    Setting("DL", link["xbee_dest_addr"] & 0xFFFFFFFF, "destination low: the coordinator")]
    else:
        out += [Setting("CH", channel, "802.15.4 channel shared by both modules"),
                Setting("MY", 0xFFFF, "64-bit source addressing (no 16-bit address)"),
                Setting("MM", 2, "802.15.4 MAC with ACKs, no Digi header (the simulated 802.15.4 profile)"),
                Setting("CE", 0, "no coordinator: point to point")]
        if dest is not None:
            out += [Setting("DH", dest >> 32, "destination high: the other module's SH"),
                    Setting("DL", dest & 0xFFFFFFFF, "destination low: the other module's SL")]
    out += [ap, Setting("BD", BD_OF_BAUD[baud], f"{baud} baud (" + ("firmware radio_baud" if vehicle else
                                                                       "the host's default baud") + ")")]
    return out


def decode(setting: Setting, raw: bytes | None) -> int | str | None:
    if raw is None:
        return None
    if isinstance(setting.value, str):
        return bytes(raw).decode("ascii", "replace").strip()
    return int.from_bytes(bytes(raw), "big")


def show(setting: Setting, v: int | str | None) -> str:
    if v is None:
        return "-"
    if isinstance(v, str):
        return repr(v)
    if setting.name == "BD" and v in BAUD_OF_BD:
        return f"{v} ({BAUD_OF_BD[v]})"
    return f"0x{v:X}" if setting.name in ("ID", "DH", "DL", "MY", "CH") else str(v)


def table(settings: list[Setting], values: dict[str, bytes | None], fix: str) -> tuple[str, int]:
    """The check table (one row per setting: value, expected, ok or what is wrong and the fix)
    and the number of wrong settings."""
    rows = [("param", "value", "expected", "status")]
    wrong = 0
    for s in settings:
        got = decode(s, values.get(s.name))
        if s.ok(got):
            status = "ok"
        else:
            wrong += 1
            status = f"WRONG: {s.why}; fix: {fix}"
        rows.append((s.name, show(s, got), show(s, s.value), status))
    widths = [max(len(r[i]) for r in rows) for i in range(3)]
    lines = ["  ".join(r[i].ljust(widths[i]) for i in range(3)) + "  " + r[3] for r in rows]
    return "\n".join(lines), wrong
