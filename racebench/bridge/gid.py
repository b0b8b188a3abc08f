"""rmw_zenoh's entity GIDs: the 128-bit XXH3 hash of the entity's liveliness token.

rmw_zenoh does not draw a GID at random: each entity (node, publisher, ...) hashes the full key
expression of its graph liveliness token (``@ros2_lv/<domain>/<zid>/...``) with XXH3-128 and
stores the low 64 bits, then the high 64 bits, each little endian, as its 16-byte GID. A
subscriber's ``message_info.publisher_gid`` (from the sample's attachment) then matches the GID
that ``ros2 topic info --verbose`` derives from the same token. :func:`rmw_gid` does the same.

XXH3-128 (xxHash, BSD-2-Clause; spec: github.com/Cyan4973/xxHash ``doc/xxhash_spec.md``) with
the default secret and seed 0, in plain Python: the inputs are short key expressions, hashed once
per publisher. 64-bit arithmetic is Python integers masked with ``_M64``.
"""

from __future__ import annotations

_M64 = (1 << 64) - 1
_P32_1, _P32_2, _P32_3 = 0x9E3779B1, 0x85EBCA77, 0xC2B2AE3D
_P64_1, _P64_2, _P64_3 = 0x9E3779B185EBCA87, 0xC2B2AE3D27D4EB4F, 0x165667B19E3779F9
_P64_4, _P64_5 = 0x85EBCA77C2B2AE63, 0x27D4EB2F165667C5
_MX1, _MX2 = 0x165667919E3779F9, 0x9FB21C651E98DF25
_SECRET = bytes.fromhex(
    "b8fe6c3923a44bbe7c01812cf721ad1cded46de9839097db7240a4a4b7b3671f"
    "cb79e64eccc0e578825ad07dccff7221b8084674f743248ee03590e6813a264c"
    "3c2852bb91c300cb88d0658b1b532ea371644897a20df94e3819ef46a9deacd8"
    "a8fa763fe39c343ff9dcbbc7c70b4f1d8a51e04bcdb45931c89f7ec9d9787364"
    "eac5ac8334d3ebc3c581a0fffa1363eb170ddd51b7f0da49d316552629d4689e"
    "2b16be587d47a1fc8ff8b8d17ad031ce45cb3a8f95160428afd7fbcabb4b407e")
_STRIPE, _BLOCK = 64, 64 * (len(_SECRET) - 64) // 8  # 64-byte stripes, 16 stripes a block


def _r64(b: bytes, i: int) -> int:
    return int.from_bytes(b[i:i + 8], "little")


def _r32(b: bytes, i: int) -> int:
    return int.from_bytes(b[i:i + 4], "little")


def _mul128(a: int, b: int) -> tuple[int, int]:
    p = a * b
    return p & _M64, (p >> 64) & _M64


def _fold64(a: int, b: int) -> int:
    lo, hi = _mul128(a, b)
    return lo ^ hi


def _avalanche(h: int) -> int:
    h ^= h >> 37
    h = (h * _MX1) & _M64
    return h ^ (h >> 32)


def _avalanche64(h: int) -> int:
    """XXH64's final mix (used by the shortest inputs)."""
    h ^= h >> 33
    h = (h * _P64_2) & _M64
    h ^= h >> 29
    h = (h * _P64_3) & _M64
    return h ^ (h >> 32)


def _swap64(x: int) -> int:
    return int.from_bytes(x.to_bytes(8, "little"), "big")


def _len_0to16(d: bytes) -> tuple[int, int]:
    n, s = len(d), _SECRET
    if n > 8:
        lo_in, hi_in = _r64(d, 0), _r64(d, n - 8)
        m_lo, m_hi = _mul128(lo_in ^ hi_in ^ _r64(s, 32) ^ _r64(s, 40), _P64_1)
        m_lo = (m_lo + ((n - 1) << 54)) & _M64
        hi_in ^= _r64(s, 48) ^ _r64(s, 56)
        m_hi = (m_hi + hi_in + (hi_in & 0xFFFFFFFF) * (_P32_2 - 1)) & _M64
        m_lo ^= _swap64(m_hi)
        h_lo, h_hi = _mul128(m_lo, _P64_2)
        return _avalanche(h_lo), _avalanche((h_hi + m_hi * _P64_2) & _M64)
    if n >= 4:
        keyed = (_r32(d, 0) + (_r32(d, n - 4) << 32)) ^ _r64(s, 16) ^ _r64(s, 24)
        m_lo, m_hi = _mul128(keyed, (_P64_1 + (n << 2)) & _M64)
        m_hi = (m_hi + (m_lo << 1)) & _M64
        m_lo ^= m_hi >> 3
        m_lo ^= m_lo >> 35
        m_lo = (m_lo * _MX2) & _M64
        return m_lo ^ (m_lo >> 28), _avalanche(m_hi)
    if n:
        lo = (d[0] << 16) | (d[n >> 1] << 24) | d[n - 1] | (n << 8)
        sw = int.from_bytes(lo.to_bytes(4, "little"), "big")
        hi = ((sw << 13) | (sw >> 19)) & 0xFFFFFFFF
        return _avalanche64(lo ^ _r32(s, 0) ^ _r32(s, 4)), _avalanche64(hi ^ _r32(s, 8) ^ _r32(s, 12))
    return _avalanche64(_r64(s, 64) ^ _r64(s, 72)), _avalanche64(_r64(s, 80) ^ _r64(s, 88))


def _mix16(d: bytes, i: int, k: int) -> int:
    return _fold64(_r64(d, i) ^ _r64(_SECRET, k), _r64(d, i + 8) ^ _r64(_SECRET, k + 8))


def _mix32(acc: list[int], d: bytes, i1: int, i2: int, k: int) -> None:
    acc[0] = ((acc[0] + _mix16(d, i1, k)) & _M64) ^ ((_r64(d, i2) + _r64(d, i2 + 8)) & _M64)
    acc[1] = ((acc[1] + _mix16(d, i2, k + 16)) & _M64) ^ ((_r64(d, i1) + _r64(d, i1 + 8)) & _M64)


def _finish_mid(acc: list[int], n: int) -> tuple[int, int]:
    lo = (acc[0] + acc[1]) & _M64
    hi = (acc[0] * _P64_1 + acc[1] * _P64_4 + n * _P64_2) & _M64
    return _avalanche(lo), (-_avalanche(hi)) & _M64


def _len_17to240(d: bytes) -> tuple[int, int]:
    n = len(d)
    acc = [(n * _P64_1) & _M64, 0]
    if n <= 128:
        for k in range((n - 1) // 32, -1, -1):  # 32-byte pairs from the middle out, then the ends
            _mix32(acc, d, 16 * k, n - 16 * (k + 1), 32 * k)
        return _finish_mid(acc, n)
    for i in range(32, 160, 32):
        _mix32(acc, d, i - 32, i - 16, i - 32)
    acc = [_avalanche(acc[0]), _avalanche(acc[1])]
    for i in range(160, n + 1, 32):
        _mix32(acc, d, i - 32, i - 16, 3 + i - 160)
    _mix32(acc, d, n - 16, n - 32, 136 - 17 - 16)
    return _finish_mid(acc, n)


def _accumulate(acc: list[int], d: bytes, i: int, k: int) -> None:
    """One 64-byte stripe at d[i:] with the secret at k."""
    for lane in range(8):
        v = _r64(d, i + 8 * lane)
        key = v ^ _r64(_SECRET, k + 8 * lane)
        acc[lane ^ 1] = (acc[lane ^ 1] + v) & _M64
        acc[lane] = (acc[lane] + (key & 0xFFFFFFFF) * (key >> 32)) & _M64


def _merge(acc: list[int], k: int, start: int) -> int:
    r = start
    for i in range(4):
        r += _fold64(acc[2 * i] ^ _r64(_SECRET, k + 16 * i), acc[2 * i + 1] ^ _r64(_SECRET, k + 16 * i + 8))
    return _avalanche(r & _M64)


def _long(d: bytes) -> tuple[int, int]:
    n = len(d)
    acc = [_P32_3, _P64_1, _P64_2, _P64_3, _P64_4, _P32_2, _P64_5, _P32_1]
    blocks = (n - 1) // _BLOCK
    for b in range(blocks):
        for st in range(_BLOCK // _STRIPE):
            _accumulate(acc, d, b * _BLOCK + st * _STRIPE, st * 8)
        for lane in range(8):  # scramble
            a = acc[lane] ^ (acc[lane] >> 47) ^ _r64(_SECRET, len(_SECRET) - 64 + 8 * lane)
            acc[lane] = (a * _P32_1) & _M64
    for st in range(((n - 1) - blocks * _BLOCK) // _STRIPE):
        _accumulate(acc, d, blocks * _BLOCK + st * _STRIPE, st * 8)
    _accumulate(acc, d, n - _STRIPE, len(_SECRET) - 64 - 7)
    return (_merge(acc, 11, (n * _P64_1) & _M64),
            _merge(acc, len(_SECRET) - 64 - 11, ~(n * _P64_2) & _M64))


def xxh3_128(data: bytes) -> tuple[int, int]:
    """XXH3-128 of ``data`` (seed 0) as (low 64 bits, high 64 bits)."""
    n = len(data)
    if n <= 16:
        return _len_0to16(data)
    if n <= 240:
        return _len_17to240(data)
    return _long(data)


def rmw_gid(liveliness_key: str) -> bytes:
    """The 16-byte GID rmw_zenoh gives the entity whose liveliness token is ``liveliness_key``."""
    lo, hi = xxh3_128(liveliness_key.encode())
    return lo.to_bytes(8, "little") + hi.to_bytes(8, "little")
