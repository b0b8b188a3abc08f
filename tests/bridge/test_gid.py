"""rmw_zenoh's GIDs: XXH3-128 of the liveliness token, against xxHash's own values."""

import pytest

from racebench.bridge.gid import rmw_gid, xxh3_128
from racebench.bridge.keys import rmw_liveliness_keys
from racebench.bridge.ros import PATH, WPNT_ARRAY

ZID = "0123456789abcdef0123456789abcdef"
TOKENS = rmw_liveliness_keys(ZID, [("global_waypoints", WPNT_ARRAY), ("global_path", PATH)])


@pytest.mark.parametrize("data, digest", [  # XXH3-128, seed 0, as xxhsum -H2 prints it (high 64 bits first)
    (b"", "99aa06d3014798d86001c324468d497f"),  # xxHash's published value
    (b"abc", "06b05ab6733a618578af5f94892f3950"),  # 1..3 bytes
    (b"racebe", "3fddf562221ff934e3d5dae4af5729a7"),  # 4..8
    (b"racebench", "0f4da38985e513a7fee3e74413bbde75"),  # 9..16
    (b"0123456789abcdefXY", "8e4a7af0083000bfffc8af71fb771272"),  # 17..128
    (TOKENS[0].encode(), "8ee9e3e3be58e6f46a3f92bf007f320a"),  # the node token, 71 bytes
    (TOKENS[1].encode(), "307e9f6e1fc1f8849c58209ef299582d"),  # a publisher token, 207 bytes: 129..240
    (b"racebench/" * 40, "1d747ad80287caf2533b2079f6e366b8"),  # > 240: the striped loop
])
def test_xxh3_128_known_answers(data, digest):
    lo, hi = xxh3_128(data)
    assert f"{hi:016x}{lo:016x}" == digest


def test_gid_of_a_known_token_is_low_then_high_little_endian():
    assert rmw_gid(TOKENS[1]) == bytes.fromhex("9c58209ef299582d")[::-1] + bytes.fromhex("307e9f6e1fc1f884")[::-1]
    assert len({rmw_gid(t) for t in TOKENS}) == 3  # node and each publisher: a GID of its own
