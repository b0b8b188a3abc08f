"""Session settings: a zenoh configuration file (access control, TLS) and its errors."""

import time

import pytest

from racebench.bridge import SessionConfig, open_session
from racebench.errors import InputError
from tests.bridge.helpers import ROOT, free_port

EXAMPLE = ROOT / "examples" / "bridge" / "zenoh-acl-tls.json5"


def test_the_documented_acl_and_tls_file_is_a_valid_zenoh_config():
    cfg = SessionConfig(mode=None, multicast_scouting=None, config_file=str(EXAMPLE)).zenoh_config()
    assert cfg.get_json("access_control/enabled") == "true"
    assert cfg.get_json("access_control/default_permission") == '"deny"'
    assert cfg.get_json("transport/link/tls/enable_mtls") == "true"
    assert cfg.get_json("mode") == '"peer"' and cfg.get_json("timestamping/enabled") == "true"


def test_a_bad_config_file_is_one_line_naming_it(tmp_path):
    bad = tmp_path / "bad.json5"
    bad.write_text("{ nonsense: 1 }")
    with pytest.raises(InputError, match=r"zenoh config file '.*bad.json5': .*unknown field `nonsense`") as err:
        SessionConfig(config_file=str(bad)).zenoh_config()
    assert "\n" not in str(err.value) and ".rs:" not in str(err.value)
    with pytest.raises(InputError, match="not found"):
        SessionConfig(config_file=str(tmp_path / "missing.json5"))


def test_access_control_from_the_file_keeps_a_publisher_out(tmp_path):
    """The car's session denies incoming puts on the line's key from anyone: a publisher in another
    session gets nothing through on it, while another key still works (the file is applied)."""
    acl = tmp_path / "car.json5"
    acl.write_text("""{ access_control: { enabled: true, default_permission: "allow",
        rules: [{ id: "no-line", messages: ["put"], flows: ["ingress"], permission: "deny",
                  key_exprs: ["racebench/acl/raceline"] }],
        subjects: [{ id: "anyone" }], policies: [{ rules: ["no-line"], subjects: ["anyone"] }] } }""")
    port = free_port()
    car = SessionConfig(listen=(f"tcp/127.0.0.1:{port}",), multicast_scouting=False, config_file=str(acl))
    planner = SessionConfig(connect=(f"tcp/127.0.0.1:{port}",), multicast_scouting=False)
    got = []
    with open_session(car) as car_session, open_session(planner) as planner_session:
        subs = [car_session.declare_subscriber(k, lambda s: got.append(str(s.key_expr)))
                for k in ("racebench/acl/raceline", "racebench/acl/other")]
        deadline = time.monotonic() + 5.0
        while "racebench/acl/other" not in got and time.monotonic() < deadline:
            planner_session.put("racebench/acl/raceline", b"line")
            planner_session.put("racebench/acl/other", b"x")
            time.sleep(0.05)
        for s in subs:
            s.undeclare()
    assert "racebench/acl/other" in got and "racebench/acl/raceline" not in got
