"""Reader of Multi-View ObMan HDF5 shards (the layout of datagen/mv_shard.h), with the checks
of the C++ reader (datagen/mv_shard.cpp MvShardReader, train/pair_data.cpp SceneIndex).

Conventions (the project's): metres; OpenCV pinhole camera (x right, y down, z forward), pixel
(u, v) centred at integer (u, v), K = [[fx, 0, cx], [0, fy, cy], [0, 0, 1]]; cam_from_world is
the 4x4 [R t; 0 0 0 1] with x_cam = R x_world + t (DUSt3R's camera_pose is its inverse,
world_from_cam); rgb uint8 HxWx3 sRGB; depth float32 HxW along the optical axis, 0 = background;
mask uint8 HxW with LABEL_* values.

Files are opened lazily, one h5py handle per shard and per process (handles are never shared
across a fork), so a Shards object can be handed to DataLoader workers. The image datasets
are deflate-compressed, one chunk per view: read_view decompresses exactly that view's chunks.
"""
import json
import os
from dataclasses import dataclass, field

try:
    import numpy as np
    import h5py
except ImportError as e:  # a clear message instead of a bare traceback deep in a worker
    raise ImportError("host3r_data needs numpy and h5py: the Debian packages python3-numpy and python3-h5py "
                      "(scripts/setup installs them) for the Debian interpreter /usr/bin/python3 (%s)" % e) from e

FORMAT = "host3r.mv_obman"
VERSION = 1  # datagen::kMvShardVersion

LABEL_BACKGROUND = 0
LABEL_HAND = 1
LABEL_OBJECT = 2
LABEL_FOREARM = 3

HAND_POSE_SIZE = 48
NUM_HAND_KEYPOINTS = 21
# Bounds checked before anything is allocated from a scene's attributes (datagen/mv_shard.h,
# core/io/image.h).
MAX_SCENE_VIEWS = 10000
MAX_HAND_SHAPE_SIZE = 4096
MAX_IMAGE_PIXELS = 100000000


class ShardError(Exception):
    """A missing, truncated, partial or malformed shard; the message names the file (and the
    scene / dataset) and says what was expected."""


@dataclass(frozen=True)
class ViewInfo:
    """Metadata of one view (no images)."""
    K: np.ndarray               # 3x3 float64
    cam_from_world: np.ndarray  # 4x4 float64
    hand_visibility: float      # visible / rendered-alone hand pixels
    object_visibility: float
    hand_pixels: int
    object_pixels: int
    fov_deg: float
    distance_m: float
    azimuth_deg: float
    elevation_deg: float
    roll_deg: float

    @property
    def world_from_cam(self):
        """Inverse of cam_from_world: [R^T, -R^T t] (DUSt3R's camera_pose)."""
        return invert_rigid(self.cam_from_world)


@dataclass(frozen=True)
class SceneInfo:
    """One scene's attributes and small arrays. `position` is its index in Shards.scenes."""
    position: int
    shard: int          # index into Shards.paths
    local: int          # scene within the shard
    group: str          # HDF5 group, scene_<index %08d>
    index: int          # the data set's scene index
    seed: int
    attempt: int
    category: str
    object_name: str
    has_forearm: bool
    grasp_valid: bool
    grasp_score: float
    skin_tone: float
    width: int
    height: int
    views: tuple        # ViewInfo per view
    world_from_object: np.ndarray = field(repr=False)
    world_from_hand: np.ndarray = field(repr=False)
    world_from_forearm: np.ndarray = field(repr=False)
    object_from_hand: np.ndarray = field(repr=False)
    hand_pose: np.ndarray = field(repr=False)       # [48] MANO-style, global rotation zero
    hand_shape: np.ndarray = field(repr=False)      # [S]
    hand_keypoints: np.ndarray = field(repr=False)  # [21, 3] hand frame

    @property
    def num_views(self):
        return len(self.views)


def invert_rigid(m):
    """a_from_b -> b_from_a for a 4x4 rigid transform (as core::Rigid3d::inverse)."""
    r = m[:3, :3]
    rt = r.T.copy()
    out = np.eye(4)
    out[:3, :3] = rt
    out[:3, 3] = -(rt @ m[:3, 3])
    return out


def depth_to_points(depth, K):
    """Camera-frame points X = K^-1 [u d, v d, d]^T of every pixel (H x W x 3 float64; rows of
    zero depth give zero points): x = (u - cx) / fx * d, as core::PinholeCamera::unproject."""
    h, w = depth.shape
    d = depth.astype(np.float64)
    u = np.arange(w, dtype=np.float64)[None, :]
    v = np.arange(h, dtype=np.float64)[:, None]
    return np.stack([(u - K[0, 2]) / K[0, 0] * d, (v - K[1, 2]) / K[1, 1] * d, d], axis=-1)


def transform_points(m, pts):
    """4x4 rigid transform applied to points [..., 3] in float64, written out as
    r[i,0] x + r[i,1] y + r[i,2] z + t[i] (the C++ evaluation order)."""
    x, y, z = pts[..., 0], pts[..., 1], pts[..., 2]
    return np.stack([m[i, 0] * x + m[i, 1] * y + m[i, 2] * z + m[i, 3] for i in range(3)], axis=-1)


# Dataset name -> (dtype, shape as a function of (V, H, W, S)), in layout order.
_DATASETS = (
    ("rgb", np.uint8, lambda V, H, W, S: (V, H, W, 3)),
    ("depth", np.float32, lambda V, H, W, S: (V, H, W)),
    ("mask", np.uint8, lambda V, H, W, S: (V, H, W)),
    ("K", np.float64, lambda V, H, W, S: (V, 3, 3)),
    ("cam_from_world", np.float64, lambda V, H, W, S: (V, 4, 4)),
    ("visibility", np.float64, lambda V, H, W, S: (V, 2)),
    ("pixels", np.int64, lambda V, H, W, S: (V, 2)),
    ("camera_params", np.float64, lambda V, H, W, S: (V, 5)),
    ("world_from_object", np.float64, lambda V, H, W, S: (4, 4)),
    ("world_from_hand", np.float64, lambda V, H, W, S: (4, 4)),
    ("world_from_forearm", np.float64, lambda V, H, W, S: (4, 4)),
    ("object_from_hand", np.float64, lambda V, H, W, S: (4, 4)),
    ("hand_pose", np.float64, lambda V, H, W, S: (HAND_POSE_SIZE,)),
    ("hand_shape", np.float64, lambda V, H, W, S: (S,)),
    ("hand_keypoints", np.float64, lambda V, H, W, S: (NUM_HAND_KEYPOINTS, 3)),
)
_IMAGES = ("rgb", "depth", "mask")
_DTYPE_NAMES = {np.dtype(np.uint8): "u8", np.dtype(np.int8): "i8", np.dtype(np.int16): "i16",
                np.dtype(np.uint16): "u16", np.dtype(np.int32): "i32", np.dtype(np.uint32): "u32",
                np.dtype(np.int64): "i64", np.dtype(np.uint64): "u64", np.dtype(np.float32): "f32",
                np.dtype(np.float64): "f64"}


def _dtype_name(dt):
    return _DTYPE_NAMES.get(np.dtype(dt), str(dt))


def _shape_text(shape):
    return "[" + ",".join(str(int(x)) for x in shape) + "]"


def _attr(node, name, where, kind):
    if name not in node.attrs:
        raise ShardError("%s: attribute '%s' is missing" % (where, name))
    v = node.attrs[name]
    if kind is str:
        if isinstance(v, bytes):
            return v.decode("utf-8")
        if isinstance(v, str):
            return v
        raise ShardError("%s: attribute '%s' is not a string" % (where, name))
    a = np.asarray(v)
    if a.size != 1:
        raise ShardError("%s: attribute '%s' has %d values, expected one" % (where, name, a.size))
    a = a.reshape(())
    if kind is int:
        if a.dtype.kind not in "iu":
            raise ShardError("%s: attribute '%s' has type %s, expected an integer" % (where, name, a.dtype))
        return int(a)
    if a.dtype.kind not in "iuf":
        raise ShardError("%s: attribute '%s' has type %s, expected a number" % (where, name, a.dtype))
    return float(a)


def check_rigid(m, what, tol):
    """The checks of core::rigid3_from_matrix: finite, bottom row (0, 0, 0, 1), R a rotation."""
    if not np.all(np.isfinite(m)):
        raise ShardError("%s: 4x4 transform has non-finite entries" % what)
    if np.max(np.abs(m[3] - np.array([0.0, 0.0, 0.0, 1.0]))) > tol:
        raise ShardError("%s: bottom row of the 4x4 transform must be (0, 0, 0, 1), got (%g, %g, %g, %g)"
                         % ((what,) + tuple(m[3])))
    r = m[:3, :3]
    err = float(np.max(np.abs(r.T @ r - np.eye(3))))
    det = float(np.linalg.det(r))
    if err > tol or det <= 0:
        raise ShardError("%s: top-left 3x3 block must be a rotation (|R^T R - I| <= %g, det > 0), got "
                         "|R^T R - I| = %.3g, det = %.6g" % (what, tol, err, det))


def find_shards(path):
    """The shard files of a folder (or of its shards/ subfolder), sorted; a single .h5 path is
    returned as is. Errors as SceneIndex: missing folder, no *.h5."""
    path = os.fspath(path)
    if not os.path.exists(path):
        raise ShardError("shard folder '%s' does not exist" % path)
    if os.path.isfile(path):
        return [path]
    shard_dir = os.path.join(path, "shards") if os.path.isdir(os.path.join(path, "shards")) else path
    paths = sorted(os.path.join(shard_dir, n) for n in os.listdir(shard_dir)
                   if n.endswith(".h5") and os.path.isfile(os.path.join(shard_dir, n)))
    if not paths:
        raise ShardError("%s: no shard files (*.h5)" % shard_dir)
    return paths


def check_sidecar(path):
    """shard_N.h5 with the sidecar shard_N.json that `datagen generate` writes must have the
    size the sidecar records (a truncated or replaced shard is an error)."""
    side = os.path.splitext(path)[0] + ".json"
    if not os.path.exists(side):
        return
    try:
        with open(side, "rb") as f:
            j = json.loads(f.read().decode("utf-8"))
    except (OSError, ValueError) as e:
        raise ShardError("%s: cannot be read as JSON: %s" % (side, e)) from e
    if (not isinstance(j, dict) or not isinstance(j.get("bytes"), int) or isinstance(j.get("bytes"), bool)
            or j["bytes"] < 0 or not isinstance(j.get("checksum"), str)):
        raise ShardError('%s: expected a shard sidecar with "bytes" and "checksum"' % side)
    got = os.path.getsize(path)
    if got != j["bytes"]:
        raise ShardError("%s: %d bytes, but its sidecar %s records %d (truncated or replaced; `host3r datagen "
                         "generate` with the same --out rewrites it)" % (path, got, os.path.basename(side), j["bytes"]))


def open_shard(path):
    """h5py.File of a shard, read-only, after the format / version / complete checks."""
    try:
        f = h5py.File(path, "r")
    except OSError as e:
        raise ShardError("%s: cannot be opened as an HDF5 shard (%s)" % (path, e)) from e
    try:
        fmt = f.attrs.get("format")
        if isinstance(fmt, bytes):
            fmt = fmt.decode("utf-8")
        if fmt != FORMAT:
            raise ShardError("%s: not a Multi-View ObMan shard (attribute 'format' != '%s')" % (path, FORMAT))
        version = _attr(f, "version", path, int)
        if version != VERSION:
            raise ShardError("%s: shard version %d, expected %d" % (path, version, VERSION))
        if "complete" not in f.attrs or _attr(f, "complete", path, int) != 1:
            raise ShardError("%s: shard is partial (no 'complete' attribute)" % path)
    except BaseException:
        f.close()
        raise
    return f


def _read_small(g, name, dtype, shape, where):
    d = _dataset(g, name, dtype, shape, where)
    try:
        return d[()]
    except OSError as e:
        raise ShardError("%s/%s: cannot be read (%s)" % (where, name, e)) from e


def _dataset(g, name, dtype, shape, where):
    if name not in g:
        raise ShardError("%s/%s: dataset is missing" % (where, name))
    d = g[name]
    if not isinstance(d, h5py.Dataset):
        raise ShardError("%s/%s: not a dataset" % (where, name))
    if d.dtype != np.dtype(dtype):
        raise ShardError("%s/%s: has type %s, expected %s" % (where, name, _dtype_name(d.dtype), _dtype_name(dtype)))
    if tuple(d.shape) != tuple(shape):
        raise ShardError("%s/%s: has shape %s, expected %s" % (where, name, _shape_text(d.shape), _shape_text(shape)))
    return d


def _read_scene_info(f, path, shard, local, group, position):
    g = f[group]
    where = "%s:/%s" % (path, group)
    a = {k: _attr(g, k, where, t) for k, t in (
        ("index", int), ("seed", int), ("attempt", int), ("category", str), ("object_name", str),
        ("has_forearm", int), ("grasp_valid", int), ("grasp_score", float), ("skin_tone", float),
        ("width", int), ("height", int), ("views", int))}
    V, H, W = a["views"], a["height"], a["width"]
    if not 1 <= V <= MAX_SCENE_VIEWS:
        raise ShardError("%s: attribute views = %d, expected 1..%d" % (where, V, MAX_SCENE_VIEWS))
    if W < 1 or H < 1 or W * H > MAX_IMAGE_PIXELS:
        raise ShardError("%s: attributes width x height = %d x %d, expected positive with at most %d pixels"
                         % (where, W, H, MAX_IMAGE_PIXELS))
    if "hand_shape" not in g or not isinstance(g["hand_shape"], h5py.Dataset):
        raise ShardError("%s/hand_shape: dataset is missing" % where)
    hs = g["hand_shape"].shape
    if len(hs) != 1 or hs[0] > MAX_HAND_SHAPE_SIZE:
        raise ShardError("%s/hand_shape: shape %s, expected a vector of at most %d coefficients"
                         % (where, _shape_text(hs), MAX_HAND_SHAPE_SIZE))
    S = int(hs[0])
    arrays = {}
    for name, dtype, shape_of in _DATASETS:
        shape = shape_of(V, H, W, S)
        if name in _IMAGES:
            _dataset(g, name, dtype, shape, where)  # shape and type only; pixels read per view
        else:
            arrays[name] = _read_small(g, name, dtype, shape, where)
    views = []
    for v in range(V):
        k = arrays["K"][v]
        vw = "%s: %s view %d" % (path, group, v)
        fx, fy, cx, cy = k[0, 0], k[1, 1], k[0, 2], k[1, 2]
        if not (np.all(np.isfinite([fx, fy, cx, cy])) and fx > 0 and fy > 0):
            raise ShardError("%s: intrinsics fx %g fy %g cx %g cy %g, expected finite with fx, fy > 0"
                             % (vw, fx, fy, cx, cy))
        check_rigid(arrays["cam_from_world"][v], vw + ": cam_from_world", 1e-5)
        cp = arrays["camera_params"][v]
        views.append(ViewInfo(
            K=k.copy(), cam_from_world=arrays["cam_from_world"][v].copy(),
            hand_visibility=float(arrays["visibility"][v, 0]), object_visibility=float(arrays["visibility"][v, 1]),
            hand_pixels=int(arrays["pixels"][v, 0]), object_pixels=int(arrays["pixels"][v, 1]),
            fov_deg=float(cp[0]), distance_m=float(cp[1]), azimuth_deg=float(cp[2]), elevation_deg=float(cp[3]),
            roll_deg=float(cp[4])))
    return SceneInfo(
        position=position, shard=shard, local=local, group=group, index=a["index"], seed=a["seed"],
        attempt=a["attempt"], category=a["category"], object_name=a["object_name"],
        has_forearm=a["has_forearm"] != 0, grasp_valid=a["grasp_valid"] != 0, grasp_score=a["grasp_score"],
        skin_tone=a["skin_tone"], width=W, height=H, views=tuple(views),
        world_from_object=arrays["world_from_object"], world_from_hand=arrays["world_from_hand"],
        world_from_forearm=arrays["world_from_forearm"], object_from_hand=arrays["object_from_hand"],
        hand_pose=arrays["hand_pose"], hand_shape=arrays["hand_shape"], hand_keypoints=arrays["hand_keypoints"])


class Shards:
    """Every scene of the shards (*.h5) in a folder, its shards/ subfolder, or one .h5 file.

    Construction reads the metadata of every scene (attributes and small arrays) and checks the
    layout: format, version, complete flag, the scene count, every dataset's type and shape,
    intrinsics, and cam_from_world; shards with a sidecar shard_N.json must have its recorded
    size. Every problem raises ShardError naming the file. Pixels are read on demand.
    """

    def __init__(self, path):
        self.root = os.fspath(path)
        self.paths = find_shards(path)
        self.shard_attrs = []
        scenes = []
        for s, p in enumerate(self.paths):
            check_sidecar(p)
            f = open_shard(p)
            try:
                attrs = {k: _attr(f, k, p, t) for k, t in (("shard", int), ("first_scene", int),
                                                          ("num_scenes", int), ("config_hash", str))}
                groups = sorted(k for k in f.keys() if k.startswith("scene_"))
                if len(groups) != attrs["num_scenes"]:
                    raise ShardError("%s: %d scene groups, expected num_scenes = %d" % (p, len(groups),
                                                                                        attrs["num_scenes"]))
                attrs["bytes"] = os.path.getsize(p)
                self.shard_attrs.append(attrs)
                for i, g in enumerate(groups):
                    scenes.append(_read_scene_info(f, p, s, i, g, len(scenes)))
            finally:
                f.close()
        self.scenes = scenes
        self._files = {}
        self._pid = os.getpid()

    def __len__(self):
        return len(self.scenes)

    def __getitem__(self, i):
        return self.scenes[i]

    def __iter__(self):
        return iter(self.scenes)

    @property
    def num_views(self):
        return sum(s.num_views for s in self.scenes)

    # h5py handles are per process: a forked DataLoader worker opens its own.
    def __getstate__(self):
        st = self.__dict__.copy()
        st["_files"] = {}
        return st

    def _file(self, shard):
        if self._pid != os.getpid():
            self._files = {}  # inherited across fork: never used, the parent still owns them
            self._pid = os.getpid()
        f = self._files.get(shard)
        if f is None:
            f = open_shard(self.paths[shard])
            self._files[shard] = f
        return f

    def close(self):
        for f in self._files.values():
            f.close()
        self._files = {}

    def _where(self, scene, view):
        s = self.scenes[scene]
        return "%s: scene %d (%s) view %d" % (self.paths[s.shard], s.local, s.group, view)

    def read_images(self, scene, view):
        """(rgb HxWx3 uint8, depth HxW float32, mask HxW uint8) of one view."""
        s = self.scenes[scene]
        if not 0 <= view < s.num_views:
            raise IndexError("scene %d has %d views, no view %d" % (scene, s.num_views, view))
        g = self._file(s.shard)[s.group]
        out = []
        for name in _IMAGES:
            try:
                out.append(g[name][view])
            except (OSError, KeyError) as e:
                raise ShardError("%s: %s cannot be read (%s)" % (self._where(scene, view), name, e)) from e
        return tuple(out)

    def read_view(self, scene, view):
        """One view as a dict: rgb, depth, mask (the labels), K, cam_from_world,
        world_from_cam, width, height and the ViewInfo fields."""
        s = self.scenes[scene]
        rgb, depth, mask = self.read_images(scene, view)
        info = s.views[view]
        out = {"rgb": rgb, "depth": depth, "mask": mask, "width": s.width, "height": s.height,
               "world_from_cam": info.world_from_cam}
        out.update(info.__dict__)
        return out

    def read_scene_images(self, scene):
        """(rgb [V,H,W,3], depth [V,H,W], mask [V,H,W]) of every view of a scene."""
        s = self.scenes[scene]
        g = self._file(s.shard)[s.group]
        out = []
        for name in _IMAGES:
            try:
                out.append(g[name][()])
            except OSError as e:
                raise ShardError("%s:/%s/%s cannot be read (%s)" % (self.paths[s.shard], s.group, name, e)) from e
        return tuple(out)

    def pointmap(self, scene, view, frame="camera"):
        """H x W x 3 float64 points of a view from its depth and K: in its camera frame
        (frame="camera") or the world (frame="world"); background pixels are zero."""
        _, depth, _ = self.read_images(scene, view)
        info = self.scenes[scene].views[view]
        pts = depth_to_points(depth, info.K)
        if frame == "camera":
            return pts
        if frame == "world":
            out = transform_points(info.world_from_cam, pts)
            out[depth <= 0] = 0.0
            return out
        raise ValueError("frame: expected 'camera' or 'world', got %r" % (frame,))
