"""Parameter loading and validation (docs/conventions.md, "Parameters")."""

import re

import pytest

from rfv.errors import RfvError
from rfv.model.params import KEYS, PARAMS_DIR, load_params


def _toml(values):
    return "\n".join(f"{k} = {v!r}" for k, v in values.items()) + "\n"


def _set1_dict():
    p = load_params("set1")
    return {k: getattr(p, k) for k in KEYS}


def test_builtin_sets_have_exactly_the_schema_keys_and_differ_only_in_h():
    p1, p2 = load_params("set1"), load_params("set2")
    diff = [k for k in KEYS if getattr(p1, k) != getattr(p2, k)]
    assert diff == ["h"]
    assert p2.h == -0.002
    assert p1.h < 0 and p1.Iz != p1.Iy
    assert 0.1 <= p1.R <= 0.15
    assert 1.0 <= p1.mB + 2 * p1.mW <= 2.0


def test_every_builtin_value_has_a_source_comment():
    for name in ("set1", "set2"):
        lines = (PARAMS_DIR / f"{name}.toml").read_text().splitlines()
        keys_seen = []
        for i, line in enumerate(lines):
            m = re.match(r"^(\w+) = ", line)
            if m:
                keys_seen.append(m.group(1))
                assert lines[i - 1].startswith("# ") and len(lines[i - 1]) > 20, (name, line)
        assert sorted(keys_seen) == sorted(KEYS)


def test_missing_key_is_named(tmp_path):
    d = _set1_dict()
    del d["Iyw"]
    f = tmp_path / "p.toml"
    f.write_text(_toml(d))
    with pytest.raises(RfvError, match="missing parameter Iyw"):
        load_params(f)


def test_unknown_key_is_named(tmp_path):
    d = _set1_dict()
    d["Izz"] = 1.0
    f = tmp_path / "p.toml"
    f.write_text(_toml(d))
    with pytest.raises(RfvError, match="unknown parameter Izz"):
        load_params(f)


@pytest.mark.parametrize("key,value", [("mB", -1.2), ("mW", 0.0), ("Ix", -0.01), ("Iz", 0.0),
                                       ("Ixw", -1e-4), ("R", 0.0), ("L", -0.1), ("mu_rr", -0.1)])
def test_bad_value_is_named(tmp_path, key, value):
    d = _set1_dict()
    d[key] = value
    f = tmp_path / "p.toml"
    f.write_text(_toml(d))
    with pytest.raises(RfvError, match=rf"parameter {key} must be"):
        load_params(f)


def test_non_number_and_non_physical_inertia(tmp_path):
    d = _set1_dict()
    d["h"] = "low"
    f = tmp_path / "p.toml"
    f.write_text(_toml(d))
    with pytest.raises(RfvError, match="parameter h must be a number"):
        load_params(f)
    d = _set1_dict()
    d["h"] = -1.0  # mB h^2 = 1.2 > Ix: no body has that inertia about b (Eq. 9)
    f.write_text(_toml(d))
    with pytest.raises(RfvError, match="parameter Ix must exceed"):
        load_params(f)


def test_non_toml_and_missing_file_name_the_file(tmp_path):
    f = tmp_path / "notes.toml"
    f.write_text("this is = not [ toml\n")
    with pytest.raises(RfvError, match=r"notes\.toml: not a TOML file"):
        load_params(f)
    b = tmp_path / "blob.bin"
    b.write_bytes(b"\xff\xfe\x00binary")
    with pytest.raises(RfvError, match=r"blob\.bin: not a TOML file"):
        load_params(b)
    with pytest.raises(RfvError, match=r"nope\.toml: no such parameter file"):
        load_params(tmp_path / "nope.toml")


def test_replace_validates():
    p = load_params("set1")
    assert p.replace(h=0.0).h == 0.0
    with pytest.raises(RfvError, match="parameter mB must be > 0"):
        p.replace(mB=0.0)
    q = p.without_dissipation()
    assert (q.mu_rr, q.mu_visc, q.CD) == (0.0, 0.0, 0.0)
