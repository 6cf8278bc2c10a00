"""Bit-exact port of host3r's counter-based generator (core/util/rng.h, rng.cpp).

Rng(seed, stream) is a pure function of (seed, stream, counter): Philox4x32-10 (Salmon et al.,
SC 2011) keyed by SplitMix64(seed), counter = (block index, stream). Substreams derive child
streams exactly as the C++ Rng::substream does, so Rng(s, 1).substream(step).substream(1 + g)
here yields the same numbers as the trainer's pair g of step `step` (train/pair_data.h).
Every method draws the same bits, in the same order, as its C++ namesake. uniform(lo, hi) and
normal(mean, stddev) round lo + (hi - lo) u and mean + stddev z once (a fused multiply-add), as
the project's default build (HOST3R_NATIVE, -march=native on an FMA CPU) compiles them; a C++
build without FMA rounds twice and may differ from these in the last bit.
"""
import math
from fractions import Fraction

_M32 = 0xFFFFFFFF
_M64 = 0xFFFFFFFFFFFFFFFF
_MUL0, _MUL1 = 0xD2511F53, 0xCD9E8D57
_WEYL0, _WEYL1 = 0x9E3779B9, 0xBB67AE85


def mix64(z):
    """SplitMix64 finaliser (uint64 -> uint64)."""
    z = (z + 0x9E3779B97F4A7C15) & _M64
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & _M64
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & _M64
    return z ^ (z >> 31)


def fma(a, b, c):
    """a * b + c rounded once (exactly, via rationals; Python 3.11 has no math.fma)."""
    if not (math.isfinite(a) and math.isfinite(b) and math.isfinite(c)):
        return a * b + c
    return float(Fraction(a) * Fraction(b) + Fraction(c))


def philox4x32(counter, key):
    """One Philox4x32-10 block: four uint32 words for a 4-word counter and a 2-word key."""
    c0, c1, c2, c3 = counter
    k0, k1 = key
    for _ in range(10):
        p0 = _MUL0 * c0
        p1 = _MUL1 * c2
        c0, c1, c2, c3 = ((p1 >> 32) ^ c1 ^ k0), p1 & _M32, ((p0 >> 32) ^ c3 ^ k1), p0 & _M32
        k0 = (k0 + _WEYL0) & _M32
        k1 = (k1 + _WEYL1) & _M32
    return (c0, c1, c2, c3)


class Rng:
    """host3r::core::Rng: seed and stream are uint64 (negative or larger values are refused)."""

    __slots__ = ("_seed", "_stream", "_key", "_counter", "_block", "_used", "_spare")

    def __init__(self, seed, stream=0):
        for name, v in (("seed", seed), ("stream", stream)):
            if not isinstance(v, int) or v < 0 or v > _M64:
                raise ValueError("Rng: %s must be an integer in [0, 2^64), got %r" % (name, v))
        self._seed = seed
        self._stream = stream
        k = mix64(seed)
        self._key = (k & _M32, k >> 32)
        self._counter = 0
        self._block = (0, 0, 0, 0)
        self._used = 4
        self._spare = None

    @property
    def seed(self):
        return self._seed

    @property
    def stream(self):
        return self._stream

    def substream(self, k):
        """A statistically independent generator for child k (C++ Rng::substream)."""
        return Rng(self._seed, mix64(self._stream ^ mix64((k + 1) & _M64)))

    def _refill(self):
        c = self._counter
        s = self._stream
        self._block = philox4x32((c & _M32, (c >> 32) & _M32, s & _M32, s >> 32), self._key)
        self._counter = (c + 1) & _M64
        self._used = 0

    def next_u32(self):
        if self._used >= 4:
            self._refill()
        v = self._block[self._used]
        self._used += 1
        return v

    def next_u64(self):
        hi = self.next_u32()
        return (hi << 32) | self.next_u32()

    def uniform(self, lo=None, hi=None):
        """Uniform in [0, 1) with 53 random bits, or in [lo, hi) as lo + (hi - lo) * u."""
        u = (self.next_u64() >> 11) * (2.0 ** -53)
        if lo is None:
            return u
        return fma(hi - lo, u, lo)

    def uniform_int(self, lo, hi):
        """Uniform integer in [lo, hi] (inclusive), unbiased (rejection as in C++)."""
        if lo > hi:
            raise ValueError("uniform_int(%d, %d)" % (lo, hi))
        rng = (hi - lo + 1) & _M64
        if rng == 0:
            x = self.next_u64()
            return x - (1 << 64) if x >> 63 else x
        limit = _M64 - _M64 % rng
        while True:
            x = self.next_u64()
            if x < limit:
                return lo + x % rng

    def normal(self, mean=None, stddev=None):
        """Standard normal (Box-Muller, both values used: the second is kept for the next call),
        or mean + stddev * z when both are given (C++ normal(mean, stddev))."""
        if self._spare is not None:
            z, self._spare = self._spare, None
        else:
            while True:
                u1 = self.uniform()
                if u1 > 0.0:
                    break
            u2 = self.uniform()
            r = math.sqrt(-2.0 * math.log(u1))
            a = 2.0 * math.pi * u2
            self._spare = r * math.sin(a)
            z = r * math.cos(a)
        return z if mean is None else fma(stddev, z, mean)

    def bernoulli(self, p):
        return self.uniform() < p
