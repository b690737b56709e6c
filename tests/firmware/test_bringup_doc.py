"""docs/bringup.md's wiring table is the one generated from pins.hpp (no drift), and the
doc covers every failure `rfv board check` can report."""

from rfv.firmware.pins import BRINGUP_MD, PINS_HPP, parse_pins, render, wiring_table


def test_wiring_table_matches_pins_hpp():
    doc = BRINGUP_MD.read_text()
    assert render(doc, wiring_table()) == doc, "run: python3 -m rfv.firmware.pins"
    pins = parse_pins(PINS_HPP.read_text())
    assert ("kEnc1A", "A", 15, 1) in pins and ("kInsRx", "C", 7, 8) in pins
    assert "| wheel 1 encoder A | PA15 | 1 |" in doc


def test_a_moved_pin_shows_as_drift(tmp_path):
    moved = tmp_path / "pins.hpp"
    moved.write_text(PINS_HPP.read_text().replace("kEnc1A{'A', 15, 1}", "kEnc1A{'A', 5, 1}"))
    doc = BRINGUP_MD.read_text()
    assert render(doc, wiring_table(moved)) != doc


def test_every_board_check_item_is_explained():
    doc = BRINGUP_MD.read_text()
    for name in ("board answers", "firmware", "reset cause", "clock", "VN-100", "INS fresh", "encoder 1",
                 "radio link", "board counters"):
        assert f"**{name}**" in doc, name
    for word in ("stlink-tools", "openocd", "udev", "NODE_F767ZI", "SAVE_INS_CONFIG", "needs a real board"):
        assert word in doc, word
