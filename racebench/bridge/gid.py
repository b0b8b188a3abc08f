"""rmw_zenoh's entity GIDs: the 128-bit XXH3 hash of the entity's liveliness token.

rmw_zenoh does not draw a GID at random: each entity (node, publisher, ...) hashes the full key
expression of its graph liveliness token (``@ros2_lv/<domain>/<zid>/...``) with XXH3-128 (seed 0)
and stores the low 64 bits, then the high 64 bits, each little endian, as its 16-byte GID. A
subscriber's ``message_info.publisher_gid`` (from the sample's attachment) then matches the GID
that ``ros2 topic info --verbose`` derives from the same token. :func:`rmw_gid` does the same,
with the xxhash package's XXH3.
"""

from __future__ import annotations

_M64 = (1 << 64) - 1


def xxh3_128(data: bytes) -> tuple[int, int]:
    """XXH3-128 of ``data`` (seed 0) as (low 64 bits, high 64 bits)."""
    import xxhash

    value = xxhash.xxh3_128_intdigest(data)
    return value & _M64, value >> 64


def rmw_gid(liveliness_key: str) -> bytes:
    """The 16-byte GID rmw_zenoh gives the entity whose liveliness token is ``liveliness_key``."""
    lo, hi = xxh3_128(liveliness_key.encode())
    return lo.to_bytes(8, "little") + hi.to_bytes(8, "little")
