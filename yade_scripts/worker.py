#!/usr/bin/python3
"""YADE worker of yadefoam: runs the DEM of one resolved scene (a `DemSetup`) inside
YADE, used as a Python library, and exchanges states with the Rust driver over stdin and
stdout in binary little-endian frames.

Run as `/usr/bin/python3 yade_scripts/worker.py SCENE.json`. The `yade` launcher is never
used: it would open a Python console (TCP 9000) and an XML-RPC server (TCP 21000). This
script opens no network port at all.

Owns: the mapping of a `DemSetup` (plus the per-pair contact table resolved on the Rust
side, see `src/backends/yade/mod.rs`) onto YADE bodies, materials and engines, the
first-step modes, the driver-side viscous dashpot and lagged local damping, and the frame
protocol. The mapping is documented in yade_scripts/README.md. To support a new model,
add it to the scene JSON on the Rust side, build it in `build_scene` and, when YADE has
no exactly equivalent engine, implement it in `Driver.in_step`.

Frames (all little endian; a magic is the 4 ASCII bytes, i.e. a u32):
  worker -> driver  YRDY u64 nparticles                             (scene built)
  driver -> worker  STEP u64 nsteps u32 flags [f64 x 3N forces]      (bit0: forces follow,
                                                                      bit1: send contacts,
                                                                      bit2: send angVel)
  worker -> driver  STAT u64 iter f64 time u64 N f64[3N] pos f64[3N] vel
                    f64 max_contact_force f64 max_unbalanced_force u64 ncontacts
                    f64 kinetic_energy [f64[3N] angular velocities]
                    [u64 nc, nc x (u64 a, u64 b, f64 normal_force)]
  driver -> worker  WALL u64 wall u32 enabled                        (remove / restore)
  worker -> driver  WACK u32 status                                  (0 = done)
  driver -> worker  SAVE                                             (checkpoint)
  worker -> driver  SAVD u64 len_scene u64 len_extra scene extra     (YADE's own binary
                                                                      scene, O.sceneToString;
                                                                      the worker's state as
                                                                      JSON)
  driver -> worker  LOAD u64 len_scene u64 len_extra scene extra     (what SAVD sent)
  worker -> driver  LDED u64 iter f64 time                           (scene loaded)
  driver -> worker  QUIT                                             (exit 0)
EOF on stdin ends the worker with status 0; any exception prints a traceback on stderr
and exits with status 1; a YADE import failure exits with status 3.
"""

import os
import sys

# The real stdout carries frames only: keep a private duplicate of it and point fd 1 at
# stderr, so that anything YADE or Python prints ends up in the log.
FRAME_FD = os.dup(1)
os.dup2(2, 1)

import json  # noqa: E402
import math  # noqa: E402
import struct  # noqa: E402
import traceback  # noqa: E402
from array import array  # noqa: E402
from collections import deque  # noqa: E402
from operator import add, attrgetter, mul  # noqa: E402

EXIT_UNAVAILABLE = 3
DEFAULT_YADE_PY = "/usr/lib/x86_64-linux-gnu/yade-double/py"

MAGIC_READY = b"YRDY"
MAGIC_STEP = b"STEP"
MAGIC_STATE = b"STAT"
MAGIC_QUIT = b"QUIT"
MAGIC_WALL = b"WALL"
MAGIC_WALL_DONE = b"WACK"
MAGIC_SAVE = b"SAVE"
MAGIC_SAVED = b"SAVD"
MAGIC_LOAD = b"LOAD"
MAGIC_LOADED = b"LDED"
# Format of the worker's part of a checkpoint (the JSON of `Driver.save`).
CHECKPOINT_FORMAT = 1
FLAG_FORCES = 1
FLAG_CONTACTS = 2
FLAG_ANGULAR = 4
# Collision masks: free particles FREE_MASK, fixed particles and wall bodies FIXED_MASK;
# the collider's avoidSelfInteractionMask = SELF_MASK keeps bodies that never move from
# pairing with one another (same mask, sharing SELF_MASK), as the native engine does.
FREE_MASK = 1
FIXED_MASK = 3
SELF_MASK = 2

LITTLE = sys.byteorder == "little"


# Runs an iterator for its side effects at C speed (the bulk loops of the exchange).
_consume = deque(maxlen=0).extend
_get_vel = attrgetter("vel")
_get_angvel = attrgetter("angVel")
_get_phys = attrgetter("phys")
_get_normal_force = attrgetter("normalForce")
_get_shear_force = attrgetter("shearForce")
_get_geom = attrgetter("geom")
_get_normal = attrgetter("normal")


def log(msg):
    sys.stderr.write("yade-worker: %s\n" % msg)
    sys.stderr.flush()


class Unsupported(Exception):
    """A scene feature the YADE backend cannot represent exactly."""


# --------------------------------------------------------------------------- I/O


def read_exact(n):
    """n bytes from stdin, or None at a clean EOF before the first byte."""
    chunks = []
    got = 0
    while got < n:
        b = os.read(0, n - got)
        if not b:
            if got == 0:
                return None
            raise EOFError("stdin closed in the middle of a frame (%d of %d bytes)" % (got, n))
        chunks.append(b)
        got += len(b)
    return b"".join(chunks)


# A yield that kept us off the CPU this long means another process wanted the core; after
# SPIN_STRIKES such yields within SPIN_STRIKE_WINDOW seconds, polling stops for SPIN_BACKOFF
# seconds (a yielding poller on a contended core waits a whole time slice of the other
# process for the CPU, far longer than a blocking read's wake-up). Same rule as the
# driver's (process.rs).
YIELD_CONTENDED = 1e-3
SPIN_BACKOFF = 1.0
SPIN_STRIKES = 3
SPIN_STRIKE_WINDOW = 0.1
_spin_suspended_until = 0.0
_spin_window = [0.0, 0]  # start of the strike window, strikes in it


def wait_for_input(seconds):
    """Poll stdin for up to `seconds`, yielding the CPU between polls, before the blocking
    read of the next frame: a worker that sleeps between its turns restarts cold and is
    woken on an idle core; one that polls on its own core answers within microseconds
    (yadefoam's backends/placement.rs). Stops polling as soon as a yield shows that the
    core is wanted by another process. Returns at once when seconds <= 0."""
    global _spin_suspended_until
    if seconds <= 0:
        return
    import select
    import time

    clock = time.monotonic
    if clock() < _spin_suspended_until:
        return
    poller = select.poll()
    poller.register(0, select.POLLIN)
    until = clock() + seconds
    while not poller.poll(0):
        before = clock()
        if before >= until:
            return
        os.sched_yield()
        after = clock()
        if after - before > YIELD_CONTENDED:
            if after - _spin_window[0] > SPIN_STRIKE_WINDOW:
                _spin_window[0], _spin_window[1] = after, 0
            _spin_window[1] += 1
            if _spin_window[1] >= SPIN_STRIKES:
                _spin_window[1] = 0
                _spin_suspended_until = after + SPIN_BACKOFF
            return


def write_all(data):
    view = memoryview(data)
    while view:
        k = os.write(FRAME_FD, view)
        view = view[k:]


def f64_bytes(values):
    a = array("d", values)
    if not LITTLE:
        a.byteswap()
    return a.tobytes()


def f64_array(data):
    a = array("d")
    a.frombytes(data)
    if not LITTLE:
        a.byteswap()
    return a


# --------------------------------------------------------------------------- YADE


def import_yade(py_path):
    """Import YADE as a library (no launcher, no servers)."""
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    sys.path.insert(0, py_path)
    try:
        import yade  # noqa: F401
        import yade.utils  # noqa: F401
        from yade import minieigenHP  # noqa: F401
    except Exception as e:  # ImportError, or a broken installation
        log("cannot import YADE from %s with %s: %s" % (py_path, sys.executable, e))
        log("install YADE (scripts/install-externals.sh) or set YADEFOAM_YADE_PY")
        sys.exit(EXIT_UNAVAILABLE)
    return yade


def exact_ratio(ks, kn):
    """A ratio r with r * kn == ks bit for bit (YADE's FrictViscoPhys stores ks as
    kRatio * kn); the neighbours of ks / kn are searched, the closest is used if none is
    exact."""
    if kn == 0.0:
        return 0.0
    r = ks / kn
    best = (abs(r * kn - ks), r)
    for direction in (math.inf, -math.inf):
        cand = r
        for _ in range(8):
            if cand * kn == ks:
                return cand
            best = min(best, (abs(cand * kn - ks), cand))
            cand = math.nextafter(cand, direction)
    return best[1]


def exact_friction_angle(mu):
    """An angle phi with tan(phi) == mu bit for bit (YADE stores tan(frictionAngle));
    the neighbours of atan(mu) are searched, and the closest is used if none is exact."""
    if mu == 0.0:
        return 0.0, True
    phi = math.atan(mu)
    best = (abs(math.tan(phi) - mu), phi)
    cand = phi
    for direction in (math.inf, -math.inf):
        cand = phi
        for _ in range(8):
            if math.tan(cand) == mu:
                return cand, True
            best = min(best, (abs(math.tan(cand) - mu), cand))
            cand = math.nextafter(cand, direction)
    return best[1], False


class DynamicPairs:
    """Particle-particle contact parameters of a radius-dependent stiffness rule with too
    many classes for a full pair table (Rust: `backends::yade::DynamicPairs`).

    After each run of YADE's collider, and before the interaction loop gives new contacts
    their physics, every pair of particles whose bounds (grown by the collider's Verlet
    distance) may overlap is found with a k-d tree in the max norm, and the class pairs
    not yet known are added to the kn/ks (or kn/kRatio) MatchMakers with the macro-micro
    stiffness computed exactly as `StiffnessRule::pair` does (same operations in the same
    order; checked at start against pairs computed by the Rust function). Between
    collider runs no body leaves its grown bounds, so every pair that touches before the
    next run is a pair of this one."""

    def __init__(self, driver, dyn, setup, res, phi):
        import numpy as np
        from scipy.spatial import cKDTree

        self.np = np
        self.KDTree = cKDTree
        self.driver = driver
        self.phi = phi
        self.alpha = float(dyn["alpha"])
        self.beta = float(dyn["beta"])
        self.gamma = float(dyn["gamma"])
        pcls = [c for c in res["classes"] if not c["wall"]]
        self.C = len(pcls)
        mats = setup["materials"]
        self.cr = np.array([float(c["radius"]) for c in pcls])
        self.ce = np.array([float(mats[int(c["material"])]["young"]) for c in pcls])
        self.cnu = np.array([float(mats[int(c["material"])]["poisson"]) for c in pcls])
        particles = setup["particles"]
        self.pcls = np.array([int(c) for c in res["particle_class"]], dtype=np.int64)
        self.rad = np.array([float(p["radius"]) for p in particles])
        self.fixed = np.array([bool(p["fixed"]) for p in particles], dtype=bool)
        self.rmax = float(self.rad.max())
        self.known = np.zeros(0, dtype=np.int64)
        self.last_run = -1
        self.runs = 0
        self.seconds = 0.0
        chk = dyn["check"]
        a = np.array([int(p["a"]) for p in chk], dtype=np.int64)
        b = np.array([int(p["b"]) for p in chk], dtype=np.int64)
        kn, ks = self.params(a, b)
        want_kn = np.array([float(p["kn"]) for p in chk])
        want_ks = np.array([float(p["ks"]) for p in chk])
        bad = np.nonzero((kn != want_kn) | (ks != want_ks))[0]
        if bad.size:
            k = int(bad[0])
            raise RuntimeError(
                "the worker's macro-micro stiffness differs from the native one for %d of %d "
                "class pairs (classes %d, %d: kn %r against %r)"
                % (bad.size, len(chk), a[k], b[k], kn[k], want_kn[k]))
        # YADE 2023's MatchMaker keeps earlier entries when `matches` is updated; if a
        # build does not, every update passes all entries.
        import yade
        probe = yade.MatchMaker(matches=[(0, 1, 1.0)], algo="val", val=0.0)
        probe.updateAttrs({"matches": [(2, 3, 2.0)]})
        self.cumulative = not (probe(0, 1) == 1.0 and probe(2, 3) == 2.0)
        self.all = ([], [])

    def attach(self, ip2):
        """The MatchMakers of the interaction-physics functor to extend."""
        d = self.driver
        self.frict_visco = d.frict_visco
        self.mm_kn = ip2.kn
        self.mm_second = ip2.kRatio if d.frict_visco else ip2.ks
        self.base = (list(map(tuple, self.mm_kn.matches)),
                     list(map(tuple, self.mm_second.matches)))

    def save(self):
        """The class pairs registered so far (JSON)."""
        return {"known": self.known.tolist(), "runs": self.runs, "seconds": self.seconds}

    def load(self, saved, ip2):
        """Registered pairs of a checkpoint; `ip2` the loaded scene's physics functor. Its
        MatchMakers come back with the `matches` they held when saved, which (YADE 2023
        keeping earlier entries internally, see `cumulative`) need not list every pair
        registered: the base table and every known pair are given to them again, with the
        same stiffness values (`params` is deterministic)."""
        np = self.np
        base = self.base
        self.attach(ip2)
        self.base = base
        codes = np.array(saved["known"], dtype=np.int64)
        first, second = self.entries(codes) if codes.size else ([], [])
        self.mm_kn.updateAttrs({"matches": base[0] + first})
        self.mm_second.updateAttrs({"matches": base[1] + second})
        self.all = (first, second) if self.cumulative else ([], [])
        self.known = codes
        self.runs = int(saved["runs"])
        self.seconds = float(saved["seconds"])
        self.last_run = -1

    def params(self, a, b):
        """kn, ks of class pairs (a, b): SPEC Eq. 2.1-2.2 in the operation order of
        `StiffnessRule::pair` (src/dem/setup.rs)."""
        np = self.np
        ra, rb = self.cr[a], self.cr[b]

        def harmonic(x, y):
            s = x + y
            with np.errstate(divide="ignore", invalid="ignore"):
                return np.where(s == 0.0, 0.0, 2.0 * x * y / s)

        e_ab = harmonic(self.ce[a], self.ce[b])
        nu = harmonic(self.cnu[a], self.cnu[b])
        rmin = np.minimum(ra, rb)
        a_int = math.pi * (rmin * rmin)
        d_eq = ra + rb
        al, be, ga = self.alpha, self.beta, self.gamma
        kn = e_ab * a_int / d_eq * (1.0 + al) / (be * (1.0 + nu) + ga * (1.0 - al * nu))
        ks = kn * (1.0 - al * nu) / (1.0 + nu)
        return kn, ks

    def after_collider(self):
        """PyRunner between the collider and the interaction loop (every step); errors
        are raised after the step."""
        try:
            run = self.driver.collider.numAction
            if run != self.last_run:
                self.last_run = run
                self.register()
        except Exception:
            self.driver.step_error = traceback.format_exc()

    def register(self):
        import time

        t0 = time.perf_counter()
        np = self.np
        d = self.driver
        n = d.n
        pts = np.empty((n, 3))
        for ax in range(3):
            pts[:, ax] = d.coords(ax)[0][:n]
        vd = max(float(d.collider.verletDist), 0.0)
        slack = 1.0 + 1e-9
        tree = self.KDTree(pts)
        pairs = tree.query_pairs(r=(2.0 * self.rmax + 2.0 * vd) * slack, p=np.inf,
                                 output_type="ndarray")
        self.runs += 1
        if len(pairs):
            i, j = pairs[:, 0], pairs[:, 1]
            gap = np.abs(pts[i] - pts[j]).max(axis=1)
            keep = (gap <= (self.rad[i] + self.rad[j] + 2.0 * vd) * slack) & ~(
                self.fixed[i] & self.fixed[j])
            a, b = self.pcls[i[keep]], self.pcls[j[keep]]
            codes = np.unique(np.minimum(a, b) * self.C + np.maximum(a, b))
            if self.known.size and codes.size:
                at = np.minimum(np.searchsorted(self.known, codes), self.known.size - 1)
                codes = codes[self.known[at] != codes]
            if codes.size:
                self.add(codes)
        self.seconds += time.perf_counter() - t0

    def add(self, codes):
        first, second = self.entries(codes)
        if self.cumulative:
            self.all[0].extend(first)
            self.all[1].extend(second)
            first = self.base[0] + self.all[0]
            second = self.base[1] + self.all[1]
        self.mm_kn.updateAttrs({"matches": first})
        self.mm_second.updateAttrs({"matches": second})
        self.known = self.np.union1d(self.known, codes)

    def entries(self, codes):
        """The (a, b, kn) and (a, b, ks or kRatio) MatchMaker entries of class-pair codes."""
        np = self.np
        lo, hi = codes // self.C, codes % self.C
        kn, ks = self.params(lo, hi)
        lo_l, hi_l = lo.tolist(), hi.tolist()
        first = list(zip(lo_l, hi_l, kn.tolist()))
        if self.frict_visco:
            ratio = ks / kn
            second_v = ratio.tolist()
            for k in np.nonzero(ratio * kn != ks)[0].tolist():
                second_v[k] = exact_ratio(float(ks[k]), float(kn[k]))
        else:
            second_v = ks.tolist()
        return first, list(zip(lo_l, hi_l, second_v))

    def summary(self):
        return ("particle pairs registered: %d class pairs in %d collider runs, %.3f s"
                % (self.known.size, self.runs, self.seconds))


class Driver:
    def __init__(self, scene):
        import yade
        from yade import utils, _utils
        from yade.minieigenHP import Vector3, Quaternion

        self.yade = yade
        self.Vector3 = Vector3
        self.Quaternion = Quaternion
        self.coords = _utils.coordsAndDisplacements
        self.O = yade.Omega()
        O = self.O
        O.reset()
        setup = scene["setup"]
        res = scene["resolved"]
        options = scene.get("options", {})
        self.dt = float(setup["dt"])
        self.gravity = [float(c) for c in setup["gravity"]]
        self.first_mode = setup["first_step"]
        damping = setup["damping"]
        self.viscous_ratio = float(damping["viscous_ratio"])
        self.viscous_mass = damping["viscous_mass"]
        self.viscous_tangential = bool(damping["viscous_tangential"])
        self.clamp_tension = bool(damping["clamp_tension"])
        self.local_alpha = float(damping["local_alpha"])
        self.local_velocity = damping["local_velocity"]
        self.dashpot_mode = options.get("dashpot", "driver")
        self.spin_wait = float(options.get("spin_wait_s", 0.0))
        if self.first_mode not in ("yade", "pfc", "leapfrog"):
            raise Unsupported("first_step %r" % self.first_mode)
        if self.viscous_mass not in ("equivalent", "particle"):
            raise Unsupported("viscous_mass %r" % self.viscous_mass)
        if self.local_velocity not in ("predicted", "lagged"):
            raise Unsupported("local_velocity %r" % self.local_velocity)
        if self.dashpot_mode not in ("driver", "frict_visco"):
            raise Unsupported("dashpot %r" % self.dashpot_mode)
        # YADE's own viscous law (FrictViscoPhys): dashpot in C++, only for what it can
        # express (see README.md: it scales the sphere-sphere normal velocity).
        self.frict_visco = self.dashpot_mode == "frict_visco" and self.viscous_ratio != 0.0
        if self.frict_visco:
            for what, bad in (("clamp_tension", self.clamp_tension),
                              ("viscous_tangential", self.viscous_tangential),
                              ("viscous_mass = particle", self.viscous_mass != "equivalent")):
                if bad:
                    raise Unsupported("%s with the frict_visco dashpot" % what)

        particles = setup["particles"]
        walls = setup["walls"]
        n = self.n = len(particles)
        nclass = len(res["classes"])
        masses = res["masses"]
        inertia = res["inertia"]
        if len(masses) != n or len(inertia) != n or len(res["particle_class"]) != n:
            raise ValueError("resolved table does not match the particle count")
        if len(res["wall_class"]) != len(walls) or len(res["wall_bodies"]) != len(walls):
            raise ValueError("resolved table does not match the wall count")

        # One YADE material per contact class (particle classes first, then wall
        # classes). Stiffness and friction come from the pair table through
        # MatchMakers, so the materials' own moduli are never used.
        for k, c in enumerate(res["classes"]):
            if self.frict_visco:
                mat = yade.FrictViscoMat(density=float(c["density"]), young=1.0, poisson=1.0,
                                         frictionAngle=0.0, betan=self.viscous_ratio,
                                         label="class%d" % k)
            else:
                mat = yade.FrictMat(density=float(c["density"]), young=1.0, poisson=1.0,
                                    frictionAngle=0.0, label="class%d" % k)
            mid = O.materials.append(mat)
            if mid != k:
                raise RuntimeError("material id %d for class %d" % (mid, k))
        kn_matches, ks_matches, kr_matches, fa_matches = [], [], [], []
        inexact = []
        self.any_friction = False
        for p in res["pairs"]:
            a, b = int(p["a"]), int(p["b"])
            if not (0 <= a < nclass and 0 <= b < nclass):
                raise ValueError("pair (%d, %d) names an unknown class" % (a, b))
            kn, ks, mu = float(p["kn"]), float(p["ks"]), float(p["friction"])
            kn_matches.append((a, b, kn))
            ks_matches.append((a, b, ks))
            kr_matches.append((a, b, exact_ratio(ks, kn)))
            phi, exact = exact_friction_angle(mu)
            if not exact:
                inexact.append(mu)
            fa_matches.append((a, b, phi))
            self.any_friction = self.any_friction or mu != 0.0
        # Particle-particle pairs registered while running (many radius classes).
        dyn = res.get("dynamic_pairs")
        self.dyn = None
        if dyn is not None:
            phi_pp, exact = exact_friction_angle(float(dyn["friction"]))
            if not exact:
                inexact.append(float(dyn["friction"]))
            self.any_friction = self.any_friction or float(dyn["friction"]) != 0.0
            self.dyn = DynamicPairs(self, dyn, setup, res, phi_pp)
        if inexact:
            log("friction coefficients without an exact tan(angle): %s (one ulp off)"
                % sorted(set(inexact)))

        # Bodies: particles get ids 0..N-1, walls N..N+W-1.
        blocked = setup["blocked_dofs"]
        if any(ch not in "xyzXYZ" for ch in blocked):
            raise Unsupported("blocked_dofs %r (allowed letters: xyzXYZ)" % blocked)
        bodies = []
        for i, p in enumerate(particles):
            b = utils.sphere(tuple(float(c) for c in p["position"]), float(p["radius"]),
                             material=int(res["particle_class"][i]), fixed=bool(p["fixed"]))
            b.state.mass = float(masses[i])
            inert = float(inertia[i])
            b.state.inertia = Vector3(inert, inert, inert)
            if p["fixed"]:
                b.state.vel = Vector3(0, 0, 0)
            else:
                b.state.vel = Vector3(*[float(c) for c in p["velocity"]])
                b.state.blockedDOFs = blocked
            bodies.append(b)
            if p["fixed"]:
                b.groupMask = FIXED_MASK
        # Walls: one or more bodies each (the faces of a container), ids from N on.
        self.planes = {}
        self.body_spec = {}
        self.body_wall = []
        self.wall_body_ids = [[] for _ in walls]
        for entry in res["wall_bodies"]:
            k = int(entry["wall"])
            cls = int(res["wall_class"][k])
            for spec in entry["bodies"]:
                body_id = n + len(self.body_wall)
                self.body_spec[body_id] = (spec, cls)
                bodies.append(self.make_wall_body(utils, spec, cls, body_id))
                self.body_wall.append(k)
                self.wall_body_ids[k].append(body_id)
        nw = len(self.body_wall)
        self.removed = {}
        ids = O.bodies.append(bodies)
        if list(ids) != list(range(len(bodies))):
            raise RuntimeError("unexpected body ids")

        if self.dyn is not None:
            # particle-particle pairs come later (DynamicPairs); unregistered ones get a
            # NaN stiffness, loudly
            nan = float("nan")
            kn_mm = yade.MatchMaker(matches=kn_matches, algo="val", val=nan)
            ks_mm = yade.MatchMaker(matches=ks_matches, algo="val", val=nan)
            kr_mm = yade.MatchMaker(matches=kr_matches, algo="val", val=nan)
            fa_mm = yade.MatchMaker(matches=fa_matches, algo="val", val=self.dyn.phi)
        else:
            kn_mm = yade.MatchMaker(matches=kn_matches)
            ks_mm = yade.MatchMaker(matches=ks_matches)
            kr_mm = yade.MatchMaker(matches=kr_matches)
            fa_mm = yade.MatchMaker(matches=fa_matches)
        if self.frict_visco:
            ip2 = yade.Ip2_FrictViscoMat_FrictViscoMat_FrictViscoPhys(
                kn=kn_mm, kRatio=kr_mm, frictAngle=fa_mm)
            law = yade.Law2_ScGeom_FrictViscoPhys_CundallStrackVisco(sphericalBodies=False)
            # The wall's "radius" only enters the normal-velocity rescaling
            # (r1 + r2)/(r1 + r2 - delta) here; `hertzian` makes it 1e8 r, so the
            # rescaling is 1 + delta/(1e8 r) for walls.
            ig2_wall = yade.Ig2_Wall_Sphere_ScGeom(noRatch=False, hertzian=True)
        else:
            ip2 = yade.Ip2_FrictMat_FrictMat_FrictPhys(kn=kn_mm, ks=ks_mm, frictAngle=fa_mm)
            # forces act at the contact point (torque arms as in the native engine)
            law = yade.Law2_ScGeom_FrictPhys_CundallStrack(sphericalBodies=False)
            ig2_wall = yade.Ig2_Wall_Sphere_ScGeom(noRatch=False)
        self.newton = yade.NewtonIntegrator(
            damping=self.local_alpha if self.local_velocity == "predicted" else 0.0,
            gravity=Vector3(*self.gravity), label="newton")
        self.collider = yade.InsertionSortCollider(
            [yade.Bo1_Sphere_Aabb(), yade.Bo1_Wall_Aabb(), yade.Bo1_Box_Aabb(),
             yade.Bo1_Facet_Aabb()],
            avoidSelfInteractionMask=SELF_MASK, label="collider")
        engines = [yade.ForceResetter(), self.collider]
        if self.dyn is not None:
            # after the collider, before the interaction loop creates the physics
            self.dyn.attach(ip2)
            import __main__
            __main__._yadefoam_register = self.dyn.after_collider
            # initRun: a PeriodicEngine skips the very first step otherwise
            engines.append(yade.PyRunner(command="_yadefoam_register()", iterPeriod=1,
                                         initRun=True, updateGlobals=False,
                                         label="yadefoam_pairs"))
        engines.append(
            yade.InteractionLoop(
                # shear increments from the relative velocity at the contact point
                # (no "ratcheting" rescaling of the translational part)
                [yade.Ig2_Sphere_Sphere_ScGeom(avoidGranularRatcheting=False), ig2_wall,
                 yade.Ig2_Box_Sphere_ScGeom(), yade.Ig2_Facet_Sphere_ScGeom()],
                [ip2], [law]))
        # Driver-side forces inside the step (after the contact law, before the
        # integrator): the unclamped dashpot and Cundall damping on the lagged velocity.
        self.driver_dashpot = self.viscous_ratio != 0.0 and not self.frict_visco
        self.lagged_local = self.local_alpha != 0.0 and self.local_velocity == "lagged"
        self.runner = None
        if self.driver_dashpot or self.lagged_local:
            import __main__
            __main__._yadefoam_in_step = self.in_step
            # initRun: a PeriodicEngine skips the very first step otherwise (the dashpot
            # and the lagged damping act from step 1, as in the native engine)
            self.runner = yade.PyRunner(command="_yadefoam_in_step()", iterPeriod=1,
                                        initRun=True, updateGlobals=False,
                                        label="yadefoam_in_step")
            engines.append(self.runner)
        engines.append(self.newton)
        O.engines = engines
        O.dt = self.dt

        self.forces = O.forces
        self.states = [b.state for b in O.bodies]
        self.radius = [float(p["radius"]) for p in particles] + [0.0] * nw
        self.mass = [float(m) for m in masses] + [0.0] * nw
        self.cls = ([int(c) for c in res["particle_class"]]
                    + [int(res["wall_class"][k]) for k in self.body_wall])
        self.dynamic = [not p["fixed"] for p in particles] + [False] * nw
        # contact records name a wall by N + wall index
        self.record_id = list(range(n)) + [n + k for k in self.body_wall]
        self.free = [i for i in range(n) if self.dynamic[i]]
        mask = [0.0 if ax in blocked else 1.0 for ax in "xyz"]
        self.free_mask = mask
        # some rotation of the free particles is possible (else torques need no damping)
        self.rotations_free = not all(ax in blocked for ax in "XYZ")
        self.gravity_free = [g * m for g, m in zip(self.gravity, mask)]
        self.forces_set = False
        self.step_error = None
        self.damping_suppressed = False
        self.dashpot = {}
        self.unbalanced_in_step = None
        # Exchange buffers. YADE keeps the velocity components of blocked DOFs constant
        # (State.blockedDOFs; fixed bodies block all), and a force along a blocked DOF
        # moves nothing and is masked out of the unbalanced force, so per exchange only
        # the free axes are set and fetched, with Python-level loops replaced by `map`.
        self.free_axes = [ax for ax in range(3) if "xyz"[ax] not in blocked]
        self.axis_n = [[ax] * n for ax in range(3)]
        self.perm = [Vector3(0, 0, 0) for _ in range(n)]
        self.particle_states = self.states[:n]
        self.vel_frame = [0.0] * (3 * n)
        for i in range(n):
            v = self.states[i].vel
            self.vel_frame[3 * i:3 * i + 3] = [v[0], v[1], v[2]]
        # positions along a blocked axis change only with a non-zero (constant) velocity
        # along it; the kinetic energy skips axes whose velocity is zero for good (their
        # +0.0 terms do not change the sum)
        moving = [any(self.vel_frame[ax::3]) for ax in range(3)]
        self.pos_axes = [ax for ax in range(3) if ax in self.free_axes or moving[ax]]
        self.ke_axes = self.pos_axes
        self.pos_frame = [0.0] * (3 * n)
        for ax in range(3):
            self.pos_frame[ax::3] = self.coords(ax)[0][:n]
        free = self.free
        self.all_free = len(free) == n
        self.free_true = [True] * len(free)
        self.axis_free = [[ax] * len(free) for ax in range(3)]
        self.free_mg = [[self.mass[i] * self.gravity_free[ax] for i in free] for ax in range(3)]
        self.free_half_mass = [0.5 * self.mass[i] for i in free]
        # Contact statistics of the last step, gathered inside it by the dashpot loop
        # (only for the last step of an exchange: `collect`), else None.
        self.collect = True
        self.contact_stats = None
        log("scene: %d particles, %d walls (%d bodies), %d contact classes%s, dt=%g, "
            "threads=%d, dashpot=%s"
            % (n, len(walls), nw, nclass,
               " (particle pairs registered while running)" if self.dyn else "",
               self.dt, O.numThreads,
               "none" if self.viscous_ratio == 0.0 else self.dashpot_mode))

    def make_wall_body(self, utils, spec, cls, body_id):
        """One YADE body of a wall, as resolved on the Rust side (`WallBody`)."""
        kind = spec["body"]
        if kind == "wall":
            ax = int(spec["axis"])
            sense = int(spec["sense"])
            pos = float(spec["position"])
            self.planes[body_id] = (ax, float(sense), pos)
            b = utils.wall(pos, axis=ax, sense=sense, material=cls)
            b.groupMask = FIXED_MASK
            return b
        if kind == "facet":
            verts = [tuple(float(c) for c in v) for v in spec["vertices"]]
            return utils.facet(verts, material=cls, mask=FIXED_MASK)
        if kind == "box":
            center = tuple(float(c) for c in spec["center"])
            extents = tuple(float(c) for c in spec["extents"])
            angle = float(spec["angle"])
            if angle != 0.0:
                ori = self.Quaternion(self.Vector3(*[float(c) for c in spec["axis"]]), angle)
            else:
                ori = self.Quaternion.Identity
            return utils.box(center, extents, orientation=ori, fixed=True, material=cls,
                             mask=FIXED_MASK)
        raise Unsupported("wall body %r" % kind)

    def set_wall_enabled(self, wall, enabled):
        """Remove the bodies of a wall (with their interactions) or put them back under
        their own ids; the collider picks them up again at the next step."""
        O = self.O
        for bid in self.wall_body_ids[wall]:
            if not enabled and bid not in self.removed:
                for I in O.interactions.withBodyAll(bid):
                    O.interactions.erase(I.id1, I.id2)
                self.removed[bid] = O.bodies[bid]
                O.bodies.erase(bid)
            elif enabled and bid in self.removed:
                O.bodies.insertAtId(self.removed.pop(bid), bid)
        self.dashpot = {}

    # ------------------------------------------------------------- checkpoints

    def save(self):
        """The evolving state for a checkpoint: YADE's own serialisation of the scene
        (binary, every f64 exact: bodies, real interactions with their geometry and
        shear-force history, engines with the pair tables registered so far, iteration
        and time) and, as JSON, what lives in this driver only (the removed wall bodies,
        the registered class pairs)."""
        scene = self.O.sceneToString()
        extra = {"format": CHECKPOINT_FORMAT, "n": self.n,
                 "bodies": len(self.states),
                 "removed": sorted(self.removed)}
        if self.dyn is not None:
            extra["dynamic_pairs"] = self.dyn.save()
        return scene, json.dumps(extra).encode()

    def load(self, scene, extra):
        """Put back what `save` returned, into a driver built from the same scene JSON:
        the YADE scene replaces the one just built, and every reference this driver keeps
        into it (body states, forces, engines, MatchMakers) is taken again."""
        extra = json.loads(extra.decode())
        if extra.get("format") != CHECKPOINT_FORMAT:
            raise ValueError("checkpoint of worker format %r, this worker reads %d"
                             % (extra.get("format"), CHECKPOINT_FORMAT))
        if extra["n"] != self.n or extra["bodies"] != len(self.states):
            raise ValueError("checkpoint of %d particles and %d bodies; the scene has %d and %d"
                             % (extra["n"], extra["bodies"], self.n, len(self.states)))
        if (extra.get("dynamic_pairs") is None) != (self.dyn is None):
            raise ValueError("checkpoint and scene differ in their pair registration")
        O = self.O
        O.stringToScene(scene)
        if len(O.bodies) != len(self.states):
            raise ValueError("the loaded scene has %d bodies, not %d"
                             % (len(O.bodies), len(self.states)))
        from yade import utils
        self.removed = {}
        for bid in extra["removed"]:
            if O.bodies[bid] is not None:
                raise ValueError("body %d is removed in the checkpoint but in the scene" % bid)
            spec, cls = self.body_spec[bid]
            self.removed[bid] = self.make_wall_body(utils, spec, cls, bid)
        for bid in range(len(self.states)):
            b = O.bodies[bid]
            if b is None and bid not in self.removed:
                raise ValueError("body %d is missing from the loaded scene" % bid)
            self.states[bid] = (b if b is not None else self.removed[bid]).state
        self.particle_states = self.states[:self.n]
        self.forces = O.forces
        yade = self.yade
        loops = [e for e in O.engines if isinstance(e, yade.InteractionLoop)]
        newtons = [e for e in O.engines if isinstance(e, yade.NewtonIntegrator)]
        colliders = [e for e in O.engines if isinstance(e, yade.InsertionSortCollider)]
        if len(loops) != 1 or len(newtons) != 1 or len(colliders) != 1:
            raise ValueError("the loaded scene's engines are not this worker's")
        self.newton = newtons[0]
        self.collider = colliders[0]
        self.runner = next((e for e in O.engines if isinstance(e, yade.PyRunner)
                            and e.label == "yadefoam_in_step"), None)
        if self.dyn is not None:
            self.dyn.load(extra["dynamic_pairs"], loops[0].physDispatcher.functors[0])
        # Permanent forces are not part of YADE's scene: the next STEP sets or clears them.
        self.forces_set = True
        self.dashpot = {}
        self.contact_stats = None
        self.unbalanced_in_step = None
        return O.iter, O.time

    # ------------------------------------------------------------- inside a step

    def in_step(self):
        """Called by the PyRunner between the contact law and the integrator. Errors are
        kept and raised after the step (a PyRunner would only print them)."""
        try:
            self.dashpot = {}
            self.contact_stats = None
            if self.damping_suppressed:
                return
            if self.driver_dashpot:
                self.add_dashpots()
            if self.lagged_local:
                self.add_lagged_local_damping()
        except Exception:
            self.step_error = traceback.format_exc()

    def add_dashpots(self):
        """Dashpot in parallel with each contact spring (SPEC §3.4), as the native engine
        evaluates it: F_d = -c v_n along the normal n (from the first body to the second,
        |x_b - x_a|-normalised), v_n = n.(v_b - v_a) from the current half-step lagged
        velocities, c = ratio 2 sqrt(m_eq kn); active while the contact exists, no tension
        clamp unless requested (then spring + dashpot >= 0). The forces are summed per
        body and added once per body."""
        n = self.n
        states = self.states
        mass = self.mass
        dyn = self.dynamic
        radius = self.radius
        planes = self.planes
        ratio2 = 2.0 * self.viscous_ratio
        equivalent = self.viscous_mass == "equivalent"
        clamp = self.clamp_tension
        tangential = self.viscous_tangential
        sqrt = math.sqrt
        X = self.coords(0)[0]
        Y = self.coords(1)[0]
        Z = self.coords(2)[0]
        vel = {}
        acc = {}
        # Last step of an exchange: keep each contact's dashpot force and gather the
        # contact statistics of the STATE frame here, saving a second pass.
        collect = self.collect
        store = {}
        shear = self.any_friction
        cmax = 0.0
        nc = 0
        for I in self.O.interactions:
            a = I.id1
            b = I.id2
            if a >= n or (b < n and b < a):
                a, b = b, a
            va = vel.get(a)
            if va is None:
                v = states[a].vel
                va = vel[a] = (v[0], v[1], v[2])
            phys = I.phys
            kn = phys.kn
            ma = mass[a]
            if b < n:
                vb = vel.get(b)
                if vb is None:
                    v = states[b].vel
                    vb = vel[b] = (v[0], v[1], v[2])
                dx = X[b] - X[a]
                dy = Y[b] - Y[a]
                dz = Z[b] - Z[a]
                dist = sqrt(dx * dx + dy * dy + dz * dz)
                nx = dx / dist
                ny = dy / dist
                nz = dz / dist
                delta = (radius[a] + radius[b]) - dist
                vn = nx * (vb[0] - va[0]) + ny * (vb[1] - va[1]) + nz * (vb[2] - va[2])
                mb = mass[b]
                if dyn[a] and dyn[b]:
                    meq = ma * mb / (ma + mb) if equivalent else min(ma, mb)
                else:
                    meq = ma if dyn[a] else mb
            elif b in planes:
                # sphere -> wall normal is minus the wall normal; the wall is at rest
                ax, sense, pos = planes[b]
                nx = ny = nz = 0.0
                if ax == 0:
                    nx = -sense
                elif ax == 1:
                    ny = -sense
                else:
                    nz = -sense
                xa = (X[a], Y[a], Z[a])[ax]
                delta = radius[a] - (xa - pos) * sense
                vn = nx * -va[0] + ny * -va[1] + nz * -va[2]
                meq = ma
            else:
                # box: YADE's contact geometry (normal from id1 to id2)
                g = I.geom
                gn = g.normal
                sgn = 1.0 if I.id1 == a else -1.0
                nx, ny, nz = sgn * gn[0], sgn * gn[1], sgn * gn[2]
                delta = g.penetrationDepth
                vn = nx * -va[0] + ny * -va[1] + nz * -va[2]
                meq = ma
            fd = -ratio2 * sqrt(meq * kn) * vn
            if clamp and kn * delta + fd < 0.0:
                fd = -kn * delta
            if collect:
                store[(a, b)] = fd
                total = phys.normalForce.norm() + fd
                if shear:
                    mag = sqrt(total * total + phys.shearForce.squaredNorm())
                else:
                    mag = abs(total)
                if mag > cmax:
                    cmax = mag
                nc += 1
            if fd != 0.0:
                fa = acc.get(a)
                if fa is None:
                    fa = acc[a] = [0.0, 0.0, 0.0]
                fa[0] -= fd * nx
                fa[1] -= fd * ny
                fa[2] -= fd * nz
                if b < n:
                    fb = acc.get(b)
                    if fb is None:
                        fb = acc[b] = [0.0, 0.0, 0.0]
                    fb[0] += fd * nx
                    fb[1] += fd * ny
                    fb[2] += fd * nz
            if tangential:
                self.add_tangential_dashpot(I, ratio2 * sqrt(meq * phys.ks))
        Vector3 = self.Vector3
        addF = self.forces.addF
        for i, f in acc.items():
            addF(i, Vector3(f[0], f[1], f[2]))
        self.dashpot = store
        if collect:
            self.contact_stats = (cmax, nc)

    def add_tangential_dashpot(self, I, ct):
        """Tangential dashpot -c_t v_t at the contact point (optional, SPEC §3.4)."""
        g = I.geom
        n = g.normal
        rv = g.incidentVel(I, False)  # v2 - v1 at the contact point, rotations included
        ft = (rv - n * n.dot(rv)) * (-ct)  # on body 2
        cp = g.contactPoint
        s1 = self.states[I.id1]
        s2 = self.states[I.id2]
        forces = self.forces
        forces.addF(I.id2, ft)
        forces.addF(I.id1, -ft)
        forces.addT(I.id2, (cp - s2.pos).cross(ft))
        forces.addT(I.id1, (cp - s1.pos).cross(-ft))

    def add_lagged_local_damping(self):
        """Cundall local damping on the lagged velocity v(t - dt/2) (SPEC §3.5):
        F_damp,j = -alpha |F_unbal,j| sgn(v_j), per component, also for moments;
        F_unbal includes gravity. All forces are read before any is added, so the
        force container is synchronised once."""
        alpha = self.local_alpha
        forces = self.forces
        states = self.states
        Vector3 = self.Vector3
        g = self.gravity_free
        mask = self.free_mask
        mass = self.mass
        sign = _sign
        rotations = self.rotations_free
        damp = []
        umax = 0.0
        for i in self.free:
            st = states[i]
            f = forces.f(i, True)
            m = mass[i]
            fx = f[0] * mask[0] + m * g[0]
            fy = f[1] * mask[1] + m * g[1]
            fz = f[2] * mask[2] + m * g[2]
            u = math.sqrt(fx * fx + fy * fy + fz * fz)
            if u > umax:
                umax = u
            v = st.vel
            fd = Vector3(-alpha * abs(fx) * sign(v[0]), -alpha * abs(fy) * sign(v[1]),
                         -alpha * abs(fz) * sign(v[2]))
            td = None
            if rotations:
                t = forces.t(i, True)
                w = st.angVel
                td = Vector3(-alpha * abs(t[0]) * sign(w[0]), -alpha * abs(t[1]) * sign(w[1]),
                             -alpha * abs(t[2]) * sign(w[2]))
            damp.append((i, fd, td))
        for i, fd, td in damp:
            forces.addF(i, fd)
            if td is not None:
                forces.addT(i, td)
        self.unbalanced_in_step = umax

    # ------------------------------------------------------------- stepping

    def step(self):
        self.unbalanced_in_step = None
        self.contact_stats = None
        self.O.step()
        if self.step_error is not None:
            msg = self.step_error
            self.step_error = None
            raise RuntimeError("error inside step %d:\n%s" % (self.O.iter, msg))

    def first_step(self):
        """Step 1 according to FirstStepMode (SPEC §3.6)."""
        mode = self.first_mode
        if mode == "leapfrog":
            # YADE 2023 NewtonIntegrator: full kick, damping on.
            self.step()
        elif mode == "pfc":
            # full kick, every damping force suppressed in step 1
            self.suppressed_step()
        else:
            # 2009 YADE: half kick v1 = v0 + a dt/2, x1 = x0 + v1 dt, damping applied.
            # YADE 2023 makes a full kick; the step is redone from the saved state
            # with half of YADE's velocity increment (a dt = v1 - v0).
            Vector3 = self.Vector3
            saved = []
            for i in self.free:
                st = self.states[i]
                saved.append((i, Vector3(st.pos), Vector3(st.vel), Vector3(st.angVel),
                              self.Quaternion(st.ori)))
            self.step()
            dt = self.dt
            for i, x0, v0, w0, q0 in saved:
                st = self.states[i]
                v = v0 + (st.vel - v0) * 0.5
                w = w0 + (st.angVel - w0) * 0.5
                st.vel = v
                st.pos = x0 + v * dt
                st.angVel = w
                angle = w.norm() * dt
                if angle != 0.0:
                    q = self.Quaternion(w / w.norm(), angle) * q0
                    q.normalize()
                    st.ori = q
                else:
                    st.ori = q0

    def suppressed_step(self):
        """One step without any damping force (local, dashpot)."""
        damping = self.newton.damping
        self.newton.damping = 0.0
        self.damping_suppressed = True
        saved = []
        if self.frict_visco:
            # contacts existing now keep their dashpot for later steps; new ones get
            # theirs from the materials, which are undamped during this step
            for I in self.O.interactions:
                saved.append((I.id1, I.id2, I.phys.cn))
                I.phys.cn = 0.0
            for m in self.O.materials:
                m.betan = 0.0
        try:
            self.step()
        finally:
            self.newton.damping = damping
            self.damping_suppressed = False
            if self.frict_visco:
                for m in self.O.materials:
                    m.betan = self.viscous_ratio
                restored = {(a, b): cn for a, b, cn in saved}
                for I in self.O.interactions:
                    cn = restored.get((I.id1, I.id2))
                    phys = I.phys
                    if cn is None:
                        cn = self.frict_visco_cn(I)
                    phys.cn = cn

    def frict_visco_cn(self, I):
        """cn of FrictViscoPhys for a contact created without damping, computed exactly
        as Ip2_FrictViscoMat_FrictViscoMat_FrictViscoPhys does: 2 sqrt(mbar kn) betan."""
        a, b = I.id1, I.id2
        ma, mb = self.mass[a], self.mass[b]
        if not self.dynamic[a] and self.dynamic[b]:
            mbar = mb
        elif not self.dynamic[b] and self.dynamic[a]:
            mbar = ma
        else:
            mbar = ma * mb / (ma + mb)
        crit = 2.0 * math.sqrt(mbar * I.phys.kn)
        I.phys.cn_crit = crit
        return crit * self.viscous_ratio

    def run(self, nsteps):
        """nsteps steps; the last one gathers what the STATE frame needs (`collect`)."""
        k = 0
        if nsteps > 0 and self.O.iter == 0:
            self.collect = nsteps == 1
            self.first_step()
            k = 1
        step = self.step
        self.collect = False
        while k < nsteps - 1:
            step()
            k += 1
        self.collect = True
        if k < nsteps:
            step()

    def set_forces(self, values):
        """Permanent external forces (3N values) from a STEP frame; blocked axes are
        skipped (see `free_axes`)."""
        perm = self.perm
        setitem = self.Vector3.__setitem__
        for ax in self.free_axes:
            _consume(map(setitem, perm, self.axis_n[ax], values[ax::3]))
        _consume(map(self.forces.setPermF, range(self.n), perm))
        self.forces_set = True

    def clear_forces(self):
        if self.forces_set:
            zero = self.Vector3(0, 0, 0)
            _consume(map(self.forces.setPermF, range(self.n), [zero] * self.n))
            self.forces_set = False

    # ------------------------------------------------------------- state frame

    def state_frame(self, with_contacts, with_angular=False):
        O = self.O
        n = self.n
        pos = self.pos_frame
        for ax in self.pos_axes:
            pos[ax::3] = self.coords(ax)[0][:n]
        # velocities: free axes fetched, blocked ones constant (see `free_axes`)
        vel = self.vel_frame
        if self.free_axes:
            V = list(map(_get_vel, self.particle_states))
            getitem = self.Vector3.__getitem__
            for ax in self.free_axes:
                vel[ax::3] = list(map(getitem, V, self.axis_n[ax]))
        # translational kinetic energy of the free particles, summed in particle order
        sq = None
        for ax in self.ke_axes:
            c = vel[ax::3]
            if not self.all_free:
                c = [c[i] for i in self.free]
            c2 = map(mul, c, c)
            sq = c2 if sq is None else map(add, sq, c2)
        ke = 0.0
        if sq is not None:
            for e in map(mul, self.free_half_mass, sq):
                ke += e
        # unbalanced force: everything but damping, gravity included, free DOFs only
        fmax = 0.0
        if self.unbalanced_in_step is not None:
            # the container also holds the lagged damping force: use the value
            # recorded before it was added
            fmax = self.unbalanced_in_step
        elif O.iter > 0 and self.free:
            F = list(map(self.forces.f, self.free, self.free_true))
            getitem = self.Vector3.__getitem__
            u2 = None
            for ax in self.free_axes:
                c = list(map(add, map(getitem, F, self.axis_free[ax]), self.free_mg[ax]))
                c2 = map(mul, c, c)
                u2 = list(c2) if u2 is None else list(map(add, u2, c2))
            if u2:
                fmax = math.sqrt(max(u2))
        # contacts: normal force (spring + dashpot, compression positive) and shear
        records = []
        if self.contact_stats is not None and not with_contacts:
            cmax, nc = self.contact_stats
        elif not self.dashpot and not with_contacts:
            cmax, nc = self.contact_maxima()
        else:
            cmax, nc = self.contact_records(with_contacts, records)
        parts = [MAGIC_STATE + struct.pack("<QdQ", O.iter, O.time, n),
                 f64_bytes(pos), f64_bytes(vel),
                 struct.pack("<ddQd", cmax, fmax, nc, ke)]
        if with_angular:
            W = list(map(_get_angvel, self.particle_states))
            ang = [0.0] * (3 * n)
            getitem = self.Vector3.__getitem__
            for ax in range(3):
                ang[ax::3] = list(map(getitem, W, self.axis_n[ax]))
            parts.append(f64_bytes(ang))
        if with_contacts:
            parts.append(struct.pack("<Q", len(records)))
            parts.extend(records)
        return b"".join(parts)

    def contact_maxima(self):
        """(max contact force, number of contacts) without dashpot forces kept by the
        driver, in bulk."""
        L = list(self.O.interactions)
        if not L:
            return 0.0, 0
        phys = list(map(_get_phys, L))
        forces = map(_get_normal_force, phys)
        if self.frict_visco:
            # FrictViscoPhys: normalForce holds spring and dashpot along the normal
            totals = list(map(self.Vector3.dot, forces, map(_get_normal, map(_get_geom, L))))
        else:
            totals = list(map(self.Vector3.norm, forces))
        if self.any_friction:
            shear2 = map(self.Vector3.squaredNorm, map(_get_shear_force, phys))
            mags = map(math.sqrt, map(add, map(mul, totals, totals), shear2))
        else:
            mags = map(abs, totals)
        return max(max(mags), 0.0), len(L)

    def contact_records(self, with_contacts, records):
        """(max contact force, number of contacts), appending one record per contact to
        `records` when asked; adds the driver's dashpot forces of the last step."""
        n = self.n
        cmax = 0.0
        nc = 0
        dash = self.dashpot
        signed = self.frict_visco
        shear = self.any_friction
        sqrt = math.sqrt
        for I in self.O.interactions:
            phys = I.phys
            fnv = phys.normalForce
            if signed:
                # FrictViscoPhys: normalForce holds spring and dashpot along the normal
                total = fnv.dot(I.geom.normal)
            else:
                total = fnv.norm()
            a = I.id1
            b = I.id2
            if a >= n or (b < n and b < a):
                a, b = b, a
            if dash:
                total += dash.get((a, b), 0.0)
            if shear:
                mag = sqrt(total * total + phys.shearForce.squaredNorm())
            else:
                mag = abs(total)
            if mag > cmax:
                cmax = mag
            nc += 1
            if with_contacts:
                records.append(struct.pack("<QQd", a, self.record_id[b], total))
        return cmax, nc


def _sign(x):
    return 1.0 if x > 0.0 else (-1.0 if x < 0.0 else 0.0)


def serve(driver):
    write_all(MAGIC_READY + struct.pack("<Q", driver.n))
    n = driver.n
    while True:
        wait_for_input(driver.spin_wait)
        magic = read_exact(4)
        if magic is None:
            log("stdin closed, exiting")
            return
        if magic == MAGIC_STEP:
            nsteps, flags = struct.unpack("<QI", read_exact(12))
            if flags & FLAG_FORCES:
                driver.set_forces(f64_array(read_exact(24 * n)))
            else:
                driver.clear_forces()
            driver.run(nsteps)
            write_all(driver.state_frame(bool(flags & FLAG_CONTACTS),
                                         bool(flags & FLAG_ANGULAR)))
        elif magic == MAGIC_WALL:
            wall, enabled = struct.unpack("<QI", read_exact(12))
            ok = 0 <= wall < len(driver.wall_body_ids)
            if ok:
                driver.set_wall_enabled(wall, bool(enabled))
            else:
                log("WALL names wall %d of %d" % (wall, len(driver.wall_body_ids)))
            write_all(MAGIC_WALL_DONE + struct.pack("<I", 0 if ok else 1))
        elif magic == MAGIC_SAVE:
            scene, extra = driver.save()
            write_all(MAGIC_SAVED + struct.pack("<QQ", len(scene), len(extra)) + scene + extra)
        elif magic == MAGIC_LOAD:
            ls, le = struct.unpack("<QQ", read_exact(16))
            scene = read_exact(ls) if ls else b""
            extra = read_exact(le) if le else b""
            if scene is None or extra is None:
                raise EOFError("stdin closed in the middle of a LOAD frame")
            it, t = driver.load(scene, extra)
            write_all(MAGIC_LOADED + struct.pack("<Qd", it, t))
        elif magic == MAGIC_QUIT:
            if driver.dyn is not None:
                log(driver.dyn.summary())
            log("quit")
            return
        else:
            raise RuntimeError("unknown command frame %r" % magic)


def main():
    if len(sys.argv) != 2:
        log("usage: worker.py SCENE.json")
        sys.exit(2)
    with open(sys.argv[1]) as fh:
        scene = json.load(fh)
    import_yade(os.environ.get("YADEFOAM_YADE_PY", DEFAULT_YADE_PY))
    try:
        driver = Driver(scene)
    except Unsupported as e:
        log("not supported by the YADE backend: %s" % e)
        sys.exit(4)
    serve(driver)


if __name__ == "__main__":
    try:
        main()
    except SystemExit:
        raise
    except BaseException:
        traceback.print_exc(file=sys.stderr)
        sys.stderr.flush()
        os._exit(1)
    sys.stderr.flush()
    os._exit(0)
