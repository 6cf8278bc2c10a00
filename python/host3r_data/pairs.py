"""Training pairs drawn exactly as `host3r train` draws them (train/pair_data.h, .cpp):
stratified sampling by relative rotation and occlusion bins, the co-visibility test, the crop /
zoom / colour-jitter draws, and the Rng substreams of draw_items and draw_validation_pairs.

Ground truth: the point of a target pixel is the exact back-projection of its nearest source
pixel (depth and label are taken from that pixel, RGB is bilinear), as in the C++ trainer:
a target pixel (u, v) reads the source at ((u + x0 + 0.5) / s - 0.5, (v + y0 + 0.5) / s - 0.5),
K' = [[s fx, 0, s (cx + 0.5) - 0.5 - x0], [0, s fy, s (cy + 0.5) - 0.5 - y0], [0, 0, 1]].
A pixel is valid when its label is hand (1) or object (2) and its depth is positive; the
forearm (3) and the background are excluded.
"""
import math
from dataclasses import dataclass, field, fields

import numpy as np

from .rng import Rng
from .shards import (LABEL_HAND, LABEL_OBJECT, ShardError, invert_rigid, transform_points)

_CROPS = {"full": "full", "image": "full", "hand-object": "hand-object", "hand_object": "hand-object"}
# Keys of the trainer's data section that concern its batching, not the pairs themselves.
_TRAINER_ONLY = ("symmetrize", "verify_checksums", "matches_per_pair", "match_cell", "prefetch_batches")


def parse_crop(text, what="crop"):
    """'full' | 'image' | 'hand-object' | 'hand_object' -> 'full' or 'hand-object'
    (nn::parse_crop_mode)."""
    if text not in _CROPS:
        raise ValueError("%s: expected 'full' or 'hand-object', got '%s'" % (what, text))
    return _CROPS[text]


@dataclass
class DataOptions:
    """train::DataOptions (train/train_config.h): same keys, defaults and checks."""
    resolutions: list = field(default_factory=lambda: [(128, 96), (96, 128)])  # (width, height)
    crop: str = "full"
    crop_margin: float = 0.05
    max_zoom: float = 1.3
    min_covisibility: float = 0.15
    covisibility_depth_tolerance: float = 0.02
    max_pair_draws: int = 32
    max_rotation_deg: float = 180.0
    rotation_bins: int = 6
    occlusion_bins: int = 3
    brightness: float = 0.25
    contrast: float = 0.25
    saturation: float = 0.25
    hue: float = 0.03

    @classmethod
    def from_config(cls, data):
        """From the `data:` mapping of a configs/train/*.yaml file. Unknown keys are errors;
        the trainer's batching keys (symmetrize, prefetch_batches, ...) are accepted and unused."""
        known = {f.name for f in fields(cls)}
        kw = {}
        for k, v in data.items():
            if k in known:
                kw[k] = v
            elif k not in _TRAINER_ONLY:
                raise ValueError("data.%s: unknown key (known: %s)" % (k, ", ".join(sorted(known | set(_TRAINER_ONLY)))))
        o = cls(**kw)
        o.check()
        return o

    def check(self):
        self.resolutions = [tuple(int(x) for x in r) for r in self.resolutions]
        if not self.resolutions:
            raise ValueError("data.resolutions: at least one size is needed")
        for r in self.resolutions:
            if len(r) != 2 or r[0] < 16 or r[1] < 16 or r[0] % 16 or r[1] % 16:
                raise ValueError("data.resolutions: sizes must be multiples of 16 (>= 16), got %s" % (list(r),))
        if not 1.0 <= self.max_zoom <= 4.0:
            raise ValueError("data.max_zoom must be in [1, 4], got %g" % self.max_zoom)
        parse_crop(self.crop, "data.crop")
        if not 0.0 <= self.crop_margin < 0.5:
            raise ValueError("data.crop_margin must be in [0, 0.5), got %g" % self.crop_margin)
        if not 0.0 <= self.min_covisibility <= 1.0:
            raise ValueError("data.min_covisibility must be in [0, 1], got %g" % self.min_covisibility)
        if not self.covisibility_depth_tolerance > 0.0:
            raise ValueError("data.covisibility_depth_tolerance must be > 0, got %g" % self.covisibility_depth_tolerance)
        if self.max_pair_draws < 1:
            raise ValueError("data.max_pair_draws must be >= 1, got %d" % self.max_pair_draws)
        if not 0.0 < self.max_rotation_deg <= 180.0:
            raise ValueError("data.max_rotation_deg must be in (0, 180], got %g" % self.max_rotation_deg)
        if self.rotation_bins < 1 or self.occlusion_bins < 1:
            raise ValueError("data.rotation_bins and data.occlusion_bins must be >= 1, got %d and %d"
                             % (self.rotation_bins, self.occlusion_bins))
        for x in (self.brightness, self.contrast, self.saturation):
            if not 0.0 <= x < 1.0:
                raise ValueError("data: colour jitter factors must be in [0, 1), got %g" % x)
        if not 0.0 <= self.hue <= 0.5:
            raise ValueError("data.hue must be in [0, 0.5], got %g" % self.hue)


def _lround(x):
    """std::lround on float64 arrays: halves away from zero (x - trunc(x) is exact)."""
    t = np.trunc(x)
    return (t + np.sign(x) * (np.abs(x - t) >= 0.5)).astype(np.int64)


def _matmul4(a, b):
    """4x4 product summed in k order (as Eigen's fixed-size product)."""
    out = a[:, 0:1] * b[0:1, :]
    for k in range(1, 4):
        out = out + a[:, k:k + 1] * b[k:k + 1, :]
    return out


def _hand_object(mask):
    return (mask == LABEL_HAND) | (mask == LABEL_OBJECT)


def relative_rotation_deg(cam_from_world_a, cam_from_world_b):
    """Angle of R_a R_b^T in degrees (train::relative_rotation_deg)."""
    r = cam_from_world_a[:3, :3] @ cam_from_world_b[:3, :3].T
    c = min(max((r[0, 0] + r[1, 1] + r[2, 2] - 1.0) / 2.0, -1.0), 1.0)
    return math.acos(c) * 180.0 / math.pi


def covisibility(a, b, tol, stride=2):
    """Share of a's hand-object pixels (every stride-th pixel per axis) that land inside b's
    image in front of b with b's depth within tol (relative) of the projected depth. a, b:
    view dicts of Shards.read_view."""
    h, w = a["depth"].shape
    b_from_a = _matmul4(b["cam_from_world"], invert_rigid(a["cam_from_world"]))
    depth = a["depth"][0:h:stride, 0:w:stride]
    sel = _hand_object(a["mask"][0:h:stride, 0:w:stride]) & (depth > 0) & np.isfinite(depth)
    total = int(sel.sum())
    if total == 0:
        return 0.0
    vv, uu = np.nonzero(sel)
    d = depth[vv, uu].astype(np.float64)
    u = (uu * stride).astype(np.float64)
    v = (vv * stride).astype(np.float64)
    K = a["K"]
    p = np.stack([(u - K[0, 2]) / K[0, 0] * d, (v - K[1, 2]) / K[1, 1] * d, d], axis=-1)
    q = transform_points(b_from_a, p)
    front = q[:, 2] > 0
    q = q[front]
    Kb = b["K"]
    hb, wb = b["depth"].shape
    iz = 1.0 / q[:, 2]
    x = Kb[0, 0] * q[:, 0] * iz + Kb[0, 2]
    y = Kb[1, 1] * q[:, 1] * iz + Kb[1, 2]
    inside = (x >= -0.5) & (y >= -0.5) & (x < wb - 0.5) & (y < hb - 0.5)
    x, y, z = x[inside], y[inside], q[inside, 2]
    ub = np.clip(_lround(x), 0, wb - 1)
    vb = np.clip(_lround(y), 0, hb - 1)
    db = b["depth"][vb, ub].astype(np.float64)
    seen = int(((db > 0) & (np.abs(db - z) <= tol * z)).sum())
    return seen / total


@dataclass
class ViewDraw:
    """The augmentation of one view: scale s, crop offset (x0, y0) in the scaled image, colour
    jitter factors (hue in turns)."""
    scale: float
    x0: int
    y0: int
    brightness: float = 1.0
    contrast: float = 1.0
    saturation: float = 1.0
    hue: float = 0.0


def hand_object_scale_range(view, tw, th, margin):
    """(lo, fit) of the hand-object crop (pair_data.cpp): lo, the smallest scale at which the crop
    centred on the principal point lies inside the scaled image; fit, the largest at which every
    hand-object pixel lies inside the crop's inner (1 - margin) part (>= lo)."""
    h, w = view["depth"].shape
    K = view["K"]
    cx, cy = K[0, 2] + 0.5, K[1, 2] + 0.5
    lo = max((0.5 * tw + 1.0) / max(cx, 1e-9), (0.5 * tw + 1.0) / max(w - cx, 1e-9),
             (0.5 * th + 1.0) / max(cy, 1e-9), (0.5 * th + 1.0) / max(h - cy, 1e-9))
    ys, xs = np.nonzero(_hand_object(view["mask"]))
    fit = lo
    if xs.size:
        ex = float(np.max(np.abs(xs + 0.5 - cx) + 0.5))
        ey = float(np.max(np.abs(ys + 0.5 - cy) + 0.5))
        fit = min(0.5 * tw * (1.0 - margin) / ex, 0.5 * th * (1.0 - margin) / ey)
    return lo, max(lo, fit)


def draw_view_params(view, tw, th, o, rng):
    """The crop and jitter draws of one view (rng None: no augmentation), in the C++ order."""
    h, w = view["depth"].shape
    K = view["K"]
    hand_object = parse_crop(o.crop, "data.crop") == "hand-object"
    if hand_object:
        lo, fit = hand_object_scale_range(view, tw, th, o.crop_margin)
        scale = max(lo, fit / rng.uniform(1.0, o.max_zoom)) if rng else fit
    else:
        s_min = max(tw / w, th / h) * (1.0 + 1e-9)
        scale = s_min * rng.uniform(1.0, o.max_zoom) if rng else s_min
    free_x = int(math.floor(w * scale + 1e-6)) - tw
    free_y = int(math.floor(h * scale + 1e-6)) - th
    assert free_x >= 0 and free_y >= 0, (free_x, free_y)
    if hand_object:
        x0 = min(max(int(_lround(np.float64(scale * (K[0, 2] + 0.5) - 0.5 * tw))), 0), free_x)
        y0 = min(max(int(_lround(np.float64(scale * (K[1, 2] + 0.5) - 0.5 * th))), 0), free_y)
    elif rng:
        x0 = rng.uniform_int(0, free_x)
        y0 = rng.uniform_int(0, free_y)
    else:
        x0, y0 = free_x // 2, free_y // 2
    d = ViewDraw(scale, x0, y0)
    if rng:
        d.brightness = rng.uniform(1.0 - o.brightness, 1.0 + o.brightness)
        d.contrast = rng.uniform(1.0 - o.contrast, 1.0 + o.contrast)
        d.saturation = rng.uniform(1.0 - o.saturation, 1.0 + o.saturation)
        d.hue = rng.uniform(-o.hue, o.hue + 1e-12)
    return d


def _apply_jitter(rgb01, fg, d):
    """Colour jitter of the rendered (non-background) pixels, float32 as in the C++ trainer:
    brightness, contrast about the mean luma, saturation about the pixel's gray, hue as a
    rotation of the YIQ chroma plane; clamped to [0, 1]. rgb01: 3 x N float32, modified."""
    f32 = np.float32
    c = rgb01[:, fg]
    if c.shape[1] == 0:
        return
    c = c * f32(d.brightness)
    mean = float(np.sum(0.299 * c[0].astype(np.float64) + 0.587 * c[1].astype(np.float64)
                        + 0.114 * c[2].astype(np.float64)))
    m = f32(mean / c.shape[1])
    ang = f32(2.0 * math.pi * d.hue)
    ch, sh = np.cos(ang, dtype=f32), np.sin(ang, dtype=f32)
    c = (c - m) * f32(d.contrast) + m
    gray = f32(0.299) * c[0] + f32(0.587) * c[1] + f32(0.114) * c[2]
    c = (c - gray) * f32(d.saturation) + gray
    y = f32(0.299) * c[0] + f32(0.587) * c[1] + f32(0.114) * c[2]
    ii = f32(0.596) * c[0] - f32(0.274) * c[1] - f32(0.322) * c[2]
    q = f32(0.211) * c[0] - f32(0.523) * c[1] + f32(0.312) * c[2]
    i2 = ii * ch - q * sh
    q2 = ii * sh + q * ch
    out = np.stack([y + f32(0.956) * i2 + f32(0.621) * q2,
                    y - f32(0.272) * i2 - f32(0.647) * q2,
                    y - f32(1.106) * i2 + f32(1.703) * q2])
    rgb01[:, fg] = np.clip(out, f32(0), f32(1))


@dataclass
class AugmentedView:
    """A view brought to the network size. points: camera frame of the view, float64 (the C++
    trainer stores them as float32); depth: their z where valid, else 0."""
    width: int
    height: int
    K: np.ndarray        # 3x3 float64, intrinsics of the augmented image
    rgb: np.ndarray      # 3 x H x W float32 in [-1, 1]
    points: np.ndarray   # H x W x 3 float64
    valid: np.ndarray    # H x W bool
    depth: np.ndarray    # H x W float32
    labels: np.ndarray   # H x W uint8, labels of the nearest source pixels
    draw: ViewDraw


def augment_view(view, tw, th, d):
    """train::augment_view: scale d.scale, crop (d.x0, d.y0) of the scaled image, jitter."""
    h, w = view["depth"].shape
    s, x0, y0 = d.scale, d.x0, d.y0
    if not (s > 0 and x0 >= 0 and y0 >= 0 and x0 + tw <= math.floor(w * s + 1e-6)
            and y0 + th <= math.floor(h * s + 1e-6)):
        raise ValueError("crop outside the scaled image")
    K = view["K"]
    K2 = np.array([[s * K[0, 0], 0.0, s * (K[0, 2] + 0.5) - 0.5 - x0],
                   [0.0, s * K[1, 1], s * (K[1, 2] + 0.5) - 0.5 - y0],
                   [0.0, 0.0, 1.0]])
    ys = (np.arange(th) + y0 + 0.5) / s - 0.5
    xs = (np.arange(tw) + x0 + 0.5) / s - 0.5
    yn = np.clip(_lround(ys), 0, h - 1)
    xn = np.clip(_lround(xs), 0, w - 1)
    yf = np.clip(np.floor(ys).astype(np.int64), 0, h - 1)
    xf = np.clip(np.floor(xs).astype(np.int64), 0, w - 1)
    yc = np.minimum(yf + 1, h - 1)
    xc = np.minimum(xf + 1, w - 1)
    wy = np.clip(ys - np.floor(ys), 0.0, 1.0)[:, None, None]
    wx = np.clip(xs - np.floor(xs), 0.0, 1.0)[None, :, None]
    img = view["rgb"].astype(np.float64)
    p00 = img[yf[:, None], xf[None, :]]
    p01 = img[yf[:, None], xc[None, :]]
    p10 = img[yc[:, None], xf[None, :]]
    p11 = img[yc[:, None], xc[None, :]]
    val = (1 - wy) * ((1 - wx) * p00 + wx * p01) + wy * ((1 - wx) * p10 + wx * p11)
    rgb01 = np.ascontiguousarray((val / 255.0).astype(np.float32).transpose(2, 0, 1)).reshape(3, -1)
    labels = view["mask"][yn[:, None], xn[None, :]]
    depth = view["depth"][yn[:, None], xn[None, :]]
    valid = _hand_object(labels) & (depth > 0) & np.isfinite(depth)
    dd = np.where(valid, depth, np.float32(0)).astype(np.float64)
    u = np.broadcast_to(xn[None, :].astype(np.float64), dd.shape)
    v = np.broadcast_to(yn[:, None].astype(np.float64), dd.shape)
    pts = np.stack([(u - K[0, 2]) / K[0, 0] * dd, (v - K[1, 2]) / K[1, 1] * dd, dd], axis=-1)
    if d.brightness != 1 or d.contrast != 1 or d.saturation != 1 or d.hue != 0:
        _apply_jitter(rgb01, (labels != 0).reshape(-1), d)
    rgb = (rgb01 * np.float32(2.0) - np.float32(1.0)).reshape(3, th, tw)
    return AugmentedView(width=tw, height=th, K=K2, rgb=rgb, points=pts, valid=valid,
                         depth=dd.astype(np.float32), labels=labels, draw=d)


@dataclass
class Pair:
    """One pair: augmented views, their scene (PairSampler.scenes position and Shards
    position), view indices and co-visibility."""
    view1: AugmentedView
    view2: AugmentedView
    scene: int          # position in PairSampler.scenes (SceneIndex order of the C++ trainer)
    shards_scene: int   # position in Shards.scenes
    views: tuple        # (view1, view2) indices in the scene
    covisibility: float
    cam_from_world: tuple  # 4x4 float64 of both views

    def points_in_view1(self):
        """(pts1, pts2) H x W x 3 in view 1's camera frame: the C++ trainer's ground truth."""
        cam1_from_cam2 = _matmul4(self.cam_from_world[0], invert_rigid(self.cam_from_world[1]))
        p2 = transform_points(cam1_from_cam2, self.view2.points.astype(np.float32).astype(np.float64))
        p2[~self.view2.valid] = 0.0
        return self.view1.points.astype(np.float32), p2.astype(np.float32)


class PairSampler:
    """train::PairSampler over a Shards object: candidates are every view pair (a < b) of every
    scene with at least two views; per resolution, the pairs that fit its aspect and
    max_rotation_deg go into (rotation, occlusion) cells; a draw picks a non-empty cell
    uniformly, then a pair in it, then its order, and redraws (up to max_pair_draws) while
    the co-visibility is below min_covisibility."""

    def __init__(self, shards, options):
        options.check()
        self.shards = shards
        self.options = options
        self.scenes = [s for s in shards.scenes if s.num_views >= 2]
        if not self.scenes:
            raise ShardError("%s: no scene with at least two views" % shards.root)
        cand = [(si, a, b) for si, s in enumerate(self.scenes)
                for a in range(s.num_views) for b in range(a + 1, s.num_views)]
        self.candidates = cand
        rb, ob = options.rotation_bins, options.occlusion_bins
        self.strata = []
        for tw, th in options.resolutions:
            cells = [[] for _ in range(rb * ob)]
            for c, (si, a, b) in enumerate(cand):
                m = self.scenes[si]
                if (tw > th and m.width < m.height) or (th > tw and m.height < m.width):
                    continue
                va, vb = m.views[a], m.views[b]
                rot_deg = relative_rotation_deg(va.cam_from_world, vb.cam_from_world)
                if rot_deg > options.max_rotation_deg:
                    continue
                rot = min(int(rot_deg / options.max_rotation_deg * rb), rb - 1)
                vis = min(va.object_visibility, vb.object_visibility)
                occ = min(max(int(vis * ob), 0), ob - 1)
                cells[rot * ob + occ].append(c)
            nonempty = [i for i, cell in enumerate(cells) if cell]
            if not nonempty:
                raise ShardError("%s: no scene fits the training size %dx%d (landscape sizes need scenes with width "
                                 ">= height, portrait sizes height >= width)" % (shards.root, tw, th))
            self.strata.append((cells, nonempty))

    def num_candidates(self, r):
        return sum(len(c) for c in self.strata[r][0])

    def _read(self, scene, view):
        return self.shards.read_view(self.scenes[scene].position, view)

    def _pair(self, scene, a, b, va, vb, resolution, rng, cov):
        tw, th = self.options.resolutions[resolution]
        da = draw_view_params(va, tw, th, self.options, rng)
        db = draw_view_params(vb, tw, th, self.options, rng)
        return Pair(view1=augment_view(va, tw, th, da), view2=augment_view(vb, tw, th, db), scene=scene,
                    shards_scene=self.scenes[scene].position, views=(a, b), covisibility=cov,
                    cam_from_world=(va["cam_from_world"], vb["cam_from_world"]))

    def draw(self, rng, resolution, augment):
        """PairSampler::draw: a pair for resolution index `resolution`; augment=False gives
        the covering scale, the centred crop and no jitter (validation)."""
        cells, nonempty = self.strata[resolution]
        o = self.options
        attempt = 0
        while True:
            ids = cells[nonempty[rng.uniform_int(0, len(nonempty) - 1)]]
            si, a, b = self.candidates[ids[rng.uniform_int(0, len(ids) - 1)]]
            if rng.bernoulli(0.5):
                a, b = b, a
            va, vb = self._read(si, a), self._read(si, b)
            cov = min(covisibility(va, vb, o.covisibility_depth_tolerance),
                      covisibility(vb, va, o.covisibility_depth_tolerance))
            if cov < o.min_covisibility and attempt + 1 < o.max_pair_draws:
                attempt += 1
                continue
            return self._pair(si, a, b, va, vb, resolution, rng if augment else None, cov)

    def make_pair(self, scene, view1, view2, resolution, rng=None):
        """PairSampler::make_pair: the pair of two given views (rng None: no augmentation)."""
        va, vb = self._read(scene, view1), self._read(scene, view2)
        cov = min(covisibility(va, vb, self.options.covisibility_depth_tolerance),
                  covisibility(vb, va, self.options.covisibility_depth_tolerance))
        return self._pair(scene, view1, view2, va, vb, resolution, rng, cov)


def training_pair(sampler, seed, step, g):
    """Pair g of training step `step` (draw_items): the resolution from
    Rng(seed, 1).substream(step).substream(0), the pair from .substream(1 + g)."""
    step_rng = Rng(seed, 1).substream(step)
    res = step_rng.substream(0).uniform_int(0, len(sampler.options.resolutions) - 1)
    return sampler.draw(step_rng.substream(1 + g), res, True)


def validation_pair(sampler, seed, k):
    """Held-out pair k (draw_validation_pairs): Rng(seed, 2).substream(k), resolution
    k mod the number of resolutions, no augmentation."""
    return sampler.draw(Rng(seed, 2).substream(k), k % len(sampler.options.resolutions), False)
