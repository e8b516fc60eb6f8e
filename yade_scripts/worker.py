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
                                                                      bit1: send contacts)
  worker -> driver  STAT u64 iter f64 time u64 N f64[3N] pos f64[3N] vel
                    f64 max_contact_force f64 max_unbalanced_force u64 ncontacts
                    f64 kinetic_energy [u64 nc, nc x (u64 a, u64 b, f64 normal_force)]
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

EXIT_UNAVAILABLE = 3
DEFAULT_YADE_PY = "/usr/lib/x86_64-linux-gnu/yade-double/py"

MAGIC_READY = b"YRDY"
MAGIC_STEP = b"STEP"
MAGIC_STATE = b"STAT"
MAGIC_QUIT = b"QUIT"
FLAG_FORCES = 1
FLAG_CONTACTS = 2

LITTLE = sys.byteorder == "little"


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


class Driver:
    def __init__(self, scene):
        import yade
        from yade import utils
        from yade.minieigenHP import Vector3, Quaternion

        self.yade = yade
        self.Vector3 = Vector3
        self.Quaternion = Quaternion
        self.O = yade.Omega()
        O = self.O
        O.reset()
        setup = scene["setup"]
        res = scene["resolved"]
        self.setup = setup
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
        if self.first_mode not in ("yade", "pfc", "leapfrog"):
            raise Unsupported("first_step %r" % self.first_mode)
        if self.viscous_mass not in ("equivalent", "particle"):
            raise Unsupported("viscous_mass %r" % self.viscous_mass)
        if self.local_velocity not in ("predicted", "lagged"):
            raise Unsupported("local_velocity %r" % self.local_velocity)

        particles = setup["particles"]
        walls = setup["walls"]
        self.n = len(particles)
        nclass = len(res["classes"])
        masses = res["masses"]
        inertia = res["inertia"]
        if len(masses) != self.n or len(inertia) != self.n or len(res["particle_class"]) != self.n:
            raise ValueError("resolved table does not match the particle count")
        if len(res["wall_class"]) != len(walls):
            raise ValueError("resolved table does not match the wall count")

        # One YADE material per contact class (particle classes first, then wall
        # classes). Stiffness and friction come from the pair table through
        # MatchMakers, so the material's own young/poisson are never used.
        for k, c in enumerate(res["classes"]):
            mid = O.materials.append(
                yade.FrictMat(density=float(c["density"]), young=1.0, poisson=1.0,
                              frictionAngle=0.0, label="class%d" % k))
            if mid != k:
                raise RuntimeError("material id %d for class %d" % (mid, k))
        kn_matches, ks_matches, fa_matches = [], [], []
        inexact = []
        for p in res["pairs"]:
            a, b = int(p["a"]), int(p["b"])
            if not (0 <= a < nclass and 0 <= b < nclass):
                raise ValueError("pair (%d, %d) names an unknown class" % (a, b))
            kn_matches.append((a, b, float(p["kn"])))
            ks_matches.append((a, b, float(p["ks"])))
            phi, exact = exact_friction_angle(float(p["friction"]))
            if not exact:
                inexact.append(p["friction"])
            fa_matches.append((a, b, phi))
        if inexact:
            log("friction coefficients not representable as tan(angle) exactly: %s "
                "(off by one ulp)" % sorted(set(inexact)))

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
        for k, w in enumerate(walls):
            bodies.append(self.make_wall(utils, w, int(res["wall_class"][k]), k))
        ids = O.bodies.append(bodies)
        if list(ids) != list(range(len(bodies))):
            raise RuntimeError("unexpected body ids")

        self.newton = yade.NewtonIntegrator(
            damping=self.local_alpha if self.local_velocity == "predicted" else 0.0,
            gravity=Vector3(*self.gravity), label="newton")
        engines = [
            yade.ForceResetter(),
            yade.InsertionSortCollider(
                [yade.Bo1_Sphere_Aabb(), yade.Bo1_Wall_Aabb(), yade.Bo1_Box_Aabb()],
                label="collider"),
            yade.InteractionLoop(
                # Shear increments from the relative velocity at the contact point
                # (no "ratcheting" rescaling of the translational part).
                [yade.Ig2_Sphere_Sphere_ScGeom(avoidGranularRatcheting=False),
                 yade.Ig2_Wall_Sphere_ScGeom(noRatch=False),
                 yade.Ig2_Box_Sphere_ScGeom()],
                [yade.Ip2_FrictMat_FrictMat_FrictPhys(
                    kn=yade.MatchMaker(matches=kn_matches),
                    ks=yade.MatchMaker(matches=ks_matches),
                    frictAngle=yade.MatchMaker(matches=fa_matches))],
                [yade.Law2_ScGeom_FrictPhys_CundallStrack()]),
        ]
        # Driver-side forces inside the step (after the contact law, before the
        # integrator): the unclamped dashpot and Cundall damping on the lagged velocity.
        self.lagged_local = self.local_alpha != 0.0 and self.local_velocity == "lagged"
        self.runner = None
        if self.viscous_ratio != 0.0 or self.lagged_local:
            import __main__
            __main__._yadefoam_in_step = self.in_step
            self.runner = yade.PyRunner(command="_yadefoam_in_step()", iterPeriod=1,
                                        updateGlobals=False, label="yadefoam_in_step")
            engines.append(self.runner)
        engines.append(self.newton)
        O.engines = engines
        O.dt = self.dt

        self.bodies = O.bodies
        self.forces = O.forces
        self.states = [b.state for b in O.bodies]
        self.mass = [float(m) for m in masses] + [0.0] * len(walls)
        self.dynamic = [not p["fixed"] for p in particles] + [False] * len(walls)
        self.free = [i for i in range(self.n) if self.dynamic[i]]
        mask = [0.0 if ax in blocked else 1.0 for ax in "xyz"]
        self.free_mask = mask
        self.gravity_free = [g * m for g, m in zip(self.gravity, mask)]
        self.forces_set = False
        self.step_error = None
        self.dashpot = {}
        self.unbalanced_in_step = None
        log("scene: %d particles, %d walls, %d contact classes, dt=%g, threads=%d" % (
            self.n, len(walls), nclass, self.dt, O.numThreads))

    def make_wall(self, utils, w, cls, k):
        shape = w["shape"]
        kind = shape["kind"]
        if kind == "plane":
            normal = [float(c) for c in shape["normal"]]
            axes = [a for a in range(3) if normal[a] != 0.0]
            if len(axes) != 1:
                raise Unsupported("wall %d: plane with normal %s is not axis-aligned; the YADE "
                                  "backend supports axis-aligned planes only" % (k, normal))
            ax = axes[0]
            sense = 1 if normal[ax] > 0 else -1
            return utils.wall(float(shape["point"][ax]), axis=ax, sense=sense, material=cls)
        if kind == "box":
            lo = [float(c) for c in shape["min"]]
            hi = [float(c) for c in shape["max"]]
            if any(h <= l for l, h in zip(lo, hi)):
                raise Unsupported("wall %d: box with min %s, max %s is empty" % (k, lo, hi))
            center = tuple(0.5 * (l + h) for l, h in zip(lo, hi))
            extents = tuple(0.5 * (h - l) for l, h in zip(lo, hi))
            return utils.box(center, extents, fixed=True, material=cls)
        raise Unsupported("wall %d: shape %r" % (k, kind))

    # ------------------------------------------------------------- inside a step

    def in_step(self):
        """Called by the PyRunner between the contact law and the integrator. Errors are
        kept and raised after the step (a PyRunner would only print them)."""
        try:
            self.dashpot = {}
            if self.damping_suppressed:
                return
            if self.viscous_ratio != 0.0:
                self.add_dashpots()
            if self.lagged_local:
                self.add_lagged_local_damping()
        except Exception:
            self.step_error = traceback.format_exc()

    damping_suppressed = False

    def add_dashpots(self):
        """Normal dashpot in parallel with the spring (SPEC §3.4): F_d = -c v_rel,n with
        c = ratio 2 sqrt(m_eq kn), v_rel from the current (half-step lagged) velocities,
        acting while the contact exists, without a tension clamp unless requested."""
        states = self.states
        mass = self.mass
        dyn = self.dynamic
        forces = self.forces
        ratio2 = 2.0 * self.viscous_ratio
        equivalent = self.viscous_mass == "equivalent"
        clamp = self.clamp_tension
        tangential = self.viscous_tangential
        store = {}
        for I in self.O.interactions:
            id1 = I.id1
            id2 = I.id2
            g = I.geom
            phys = I.phys
            n = g.normal
            s1 = states[id1]
            s2 = states[id2]
            v1 = s1.vel
            v2 = s2.vel
            vn = n[0] * (v2[0] - v1[0]) + n[1] * (v2[1] - v1[1]) + n[2] * (v2[2] - v1[2])
            m1 = mass[id1]
            m2 = mass[id2]
            if dyn[id1] and dyn[id2]:
                meq = m1 * m2 / (m1 + m2) if equivalent else min(m1, m2)
            else:
                meq = m1 if dyn[id1] else m2
            kn = phys.kn
            fd = -ratio2 * math.sqrt(meq * kn) * vn
            if clamp:
                fs = kn * g.penetrationDepth
                if fs + fd < 0.0:
                    fd = -fs
            f = n * fd
            forces.addF(id2, f)
            forces.addF(id1, -f)
            if tangential:
                ct = ratio2 * math.sqrt(meq * phys.ks)
                # relative velocity at the contact point, tangential part
                rv = g.incidentVel(I, False)
                rvn = n.dot(rv)
                ft = (rv - n * rvn) * (-ct)
                cp = g.contactPoint
                forces.addF(id2, ft)
                forces.addF(id1, -ft)
                forces.addT(id2, (cp - s2.pos).cross(ft))
                forces.addT(id1, (cp - s1.pos).cross(-ft))
            store[(id1, id2)] = fd
        self.dashpot = store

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
            t = forces.t(i, True)
            w = st.angVel
            damp.append((i,
                         Vector3(-alpha * abs(fx) * sign(v[0]), -alpha * abs(fy) * sign(v[1]),
                                 -alpha * abs(fz) * sign(v[2])),
                         Vector3(-alpha * abs(t[0]) * sign(w[0]), -alpha * abs(t[1]) * sign(w[1]),
                                 -alpha * abs(t[2]) * sign(w[2]))))
        for i, fd, td in damp:
            forces.addF(i, fd)
            forces.addT(i, td)
        self.unbalanced_in_step = umax

    # ------------------------------------------------------------- stepping

    def step(self):
        self.unbalanced_in_step = None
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
            damping = self.newton.damping
            self.newton.damping = 0.0
            self.damping_suppressed = True
            try:
                self.step()
            finally:
                self.newton.damping = damping
                self.damping_suppressed = False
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

    def run(self, nsteps):
        k = 0
        if nsteps > 0 and self.O.iter == 0:
            self.first_step()
            k = 1
        step = self.step
        while k < nsteps:
            step()
            k += 1

    def set_forces(self, values):
        setPermF = self.forces.setPermF
        Vector3 = self.Vector3
        for i in range(self.n):
            j = 3 * i
            setPermF(i, Vector3(values[j], values[j + 1], values[j + 2]))
        self.forces_set = True

    def clear_forces(self):
        if self.forces_set:
            zero = self.Vector3(0, 0, 0)
            for i in range(self.n):
                self.forces.setPermF(i, zero)
            self.forces_set = False

    # ------------------------------------------------------------- state frame

    def state_frame(self, with_contacts):
        O = self.O
        n = self.n
        states = self.states
        pos = [0.0] * (3 * n)
        vel = [0.0] * (3 * n)
        for i in range(n):
            st = states[i]
            p = st.pos
            v = st.vel
            j = 3 * i
            pos[j] = p[0]
            pos[j + 1] = p[1]
            pos[j + 2] = p[2]
            vel[j] = v[0]
            vel[j + 1] = v[1]
            vel[j + 2] = v[2]
        ke = 0.0
        mass = self.mass
        for i in self.free:
            j = 3 * i
            ke += 0.5 * mass[i] * (vel[j] * vel[j] + vel[j + 1] * vel[j + 1] + vel[j + 2] * vel[j + 2])
        # unbalanced force: everything but damping, gravity included, free DOFs only
        fmax = 0.0
        if self.unbalanced_in_step is not None:
            # the container also holds the lagged damping force: use the value
            # recorded before it was added
            fmax = self.unbalanced_in_step
        elif O.iter > 0:
            forces = self.forces
            g = self.gravity_free
            mask = self.free_mask
            for i in self.free:
                f = forces.f(i, True)
                m = mass[i]
                fx = f[0] * mask[0] + m * g[0]
                fy = f[1] * mask[1] + m * g[1]
                fz = f[2] * mask[2] + m * g[2]
                u = math.sqrt(fx * fx + fy * fy + fz * fz)
                if u > fmax:
                    fmax = u
        # contacts
        cmax = 0.0
        nc = 0
        clist = []
        dash = self.dashpot
        for I in O.interactions:
            phys = I.phys
            fn_vec = phys.normalForce
            fn = fn_vec.norm()
            fd = dash.get((I.id1, I.id2), 0.0)
            total_n = fn + fd
            n_vec = I.geom.normal
            fs = phys.shearForce
            if fd != 0.0:
                ftot = n_vec * total_n + fs
            else:
                ftot = fn_vec + fs
            mag = ftot.norm()
            if mag > cmax:
                cmax = mag
            nc += 1
            if with_contacts:
                a, b = I.id1, I.id2
                if a >= n and b < n:
                    a, b = b, a
                clist.append((a, b, total_n))
        head = MAGIC_STATE + struct.pack("<QdQ", O.iter, O.time, n)
        parts = [head, f64_bytes(pos), f64_bytes(vel),
                 struct.pack("<ddQd", cmax, fmax, nc, ke)]
        if with_contacts:
            parts.append(struct.pack("<Q", len(clist)))
            parts.append(b"".join(struct.pack("<QQd", a, b, f) for a, b, f in clist))
        return b"".join(parts)


def _sign(x):
    return 1.0 if x > 0.0 else (-1.0 if x < 0.0 else 0.0)


def serve(driver):
    write_all(MAGIC_READY + struct.pack("<Q", driver.n))
    n = driver.n
    while True:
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
            write_all(driver.state_frame(bool(flags & FLAG_CONTACTS)))
        elif magic == MAGIC_QUIT:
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
