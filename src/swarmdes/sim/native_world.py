"""The C source of a PyBullet world driven through PyBullet's C API (``sw_world_*``).

Compiled together with the kernels of :mod:`swarmdes.sim.native_rigid` (the world's
step calls ``sw_wrench`` and reads states as ``sw_states`` does); driven from Python by
:class:`swarmdes.sim.backends.bullet_native.NativeWorld`. The functions used are those
of bullet3's ``examples/SharedMemory/PhysicsClientC_API.h`` listed in
:data:`PYBULLET_API`, which PyBullet's extension module exports; their addresses are
handed to ``sw_bind`` (:func:`swarmdes.sim.native_rigid.bind_pybullet`).
"""

from __future__ import annotations

__all__ = ["PYBULLET_API", "WORLD_GROUND", "WORLD_RESET", "WORLD_NO_RENDERER", "WORLD_SOURCE"]

#: The PyBullet C-API functions the world uses, in the order ``sw_bind`` takes them.
PYBULLET_API = (
    "b3ConnectPhysicsDirect",
    "b3DisconnectSharedMemory",
    "b3SubmitClientCommandAndWaitStatus",
    "b3InitSyncBodyInfoCommand",
    "b3InitSyncUserDataCommand",
    "b3InitResetSimulationCommand",
    "b3InitResetSimulationSetFlags",
    "b3InitPhysicsParamCommand",
    "b3PhysicsParamSetGravity",
    "b3PhysicsParamSetTimeStep",
    "b3PhysicsParamSetRealTimeSimulation",
    "b3CreateCollisionShapeCommandInit",
    "b3CreateCollisionShapeAddPlane",
    "b3GetStatusCollisionShapeUniqueId",
    "b3CreateMultiBodyCommandInit",
    "b3CreateMultiBodyBase",
    "b3GetStatusBodyIndex",
    "b3LoadUrdfCommandInit",
    "b3LoadUrdfCommandSetFlags",
    "b3LoadUrdfCommandSetStartPosition",
    "b3LoadUrdfCommandSetStartOrientation",
    "b3InitChangeDynamicsInfo",
    "b3ChangeDynamicsInfoSetLinearDamping",
    "b3ChangeDynamicsInfoSetAngularDamping",
    "b3CreatePoseCommandInit",
    "b3CreatePoseCommandSetBasePosition",
    "b3CreatePoseCommandSetBaseOrientation",
    "b3CreatePoseCommandSetBaseLinearVelocity",
    "b3CreatePoseCommandSetBaseAngularVelocity",
    "b3RequestActualStateCommandInit",
    "b3GetStatusActualState",
    "b3ApplyExternalForceCommandInit",
    "b3ApplyExternalForce",
    "b3ApplyExternalTorque",
    "b3InitStepSimulationCommand",
    "b3CreateCustomCommand",
    "b3CustomCommandLoadPlugin",
    "b3GetStatusPluginUniqueId",
    "b3CustomCommandUnloadPlugin",
)

#: ``sw_world_new`` options: a ground plane; ``resetSimulation`` after connecting (a
#: fresh server's world is already empty: the states are bitwise the same without it);
#: unload the built-in TinyRenderer (headless: it only serves ``getCameraImage``, and
#: converting the ground plane's visual costs about 12 ms).
WORLD_GROUND, WORLD_RESET, WORLD_NO_RENDERER = 1, 2, 4

WORLD_SOURCE = r"""
/* ------------------------------------------------------------- PyBullet world */
/* PyBullet's C API (examples/SharedMemory/PhysicsClientC_API.h of bullet3), reached
   through the addresses of PYBULLET_API handed to sw_bind. Each call below issues the
   command the Python module's function of the same purpose issues, with the same
   arguments, so the world evolves as one built through `import pybullet`. */
typedef void *H;
#define N_API 39
static void *api[N_API];
static int bound = 0;
#define CALL(i, T) ((T)api[i])
typedef H (*h_v)(void);
typedef void (*v_h)(H);
typedef H (*h_h)(H);
typedef H (*h_hh)(H, H);
typedef H (*h_hi)(H, int);
typedef H (*h_hs)(H, const char *);
typedef int (*i_h)(H);
typedef int (*i_hi)(H, int);
typedef int (*i_hd)(H, double);
typedef int (*i_hddd)(H, double, double, double);
typedef int (*i_hdddd)(H, double, double, double, double);
typedef int (*i_hid)(H, int, double);
typedef int (*i_hp)(H, const double *);
typedef int (*i_hpd)(H, const double *, double);
typedef int (*i_base)(H, double, int, int, const double *, const double *, const double *,
                      const double *);
typedef int (*i_state)(H, int *, int *, int *, const double **, const double **,
                       const double **, const double **);
typedef void (*v_force)(H, int, int, const double *, const double *, int);
typedef void (*v_torque)(H, int, int, const double *, int);
typedef void (*v_hs)(H, const char *);
typedef void (*v_hi)(H, int);

int sw_bind(void **table, int count)
{
    if (count != N_API) return -1;
    for (int k = 0; k < N_API; k++) {
        if (!table[k]) return -1;
        api[k] = table[k];
    }
    bound = 1;
    return 0;
}

static H submit(H client, H command) { return CALL(2, h_hh)(client, command); }

typedef struct {
    H client;
    int n, ground_id, slots;
    int *ids;
    double *pos, *vel, *R, *om;  /* the last state read: the wrench's and the steps' input */
    double *force, *torque;
    const double *consts, *dist;
    double *rpm;
    double *out_pos, *out_vel, *out_rot, *out_om;  /* the caller's slots */
} world;

void sw_world_free(world *w)
{
    if (!w) return;
    if (w->client) CALL(1, v_h)(w->client);
    free(w->ids); free(w->pos); free(w->vel); free(w->R); free(w->om);
    free(w->force); free(w->torque);
    free(w);
}

/* Connect a fresh DIRECT server and build the world (options: WORLD_*): gravity, time
   step, no real-time stepping, a ground plane, n bodies of `urdf` at starts (n, 3)
   loaded with `flags`, without velocity damping. NULL if a command fails. */
world *sw_world_new(int n, double gravity, double dt, const char *urdf,
                    const double *starts, int flags, int options)
{
    if (!bound || n < 1) return NULL;
    world *w = calloc(1, sizeof(world));
    if (!w) return NULL;
    w->n = n;
    w->ground_id = -1;
    w->ids = calloc(n, sizeof(int));
    w->pos = calloc(3 * n, sizeof(double)); w->vel = calloc(3 * n, sizeof(double));
    w->R = calloc(9 * n, sizeof(double)); w->om = calloc(3 * n, sizeof(double));
    w->force = calloc(3 * n, sizeof(double)); w->torque = calloc(3 * n, sizeof(double));
    if (!w->ids || !w->pos || !w->vel || !w->R || !w->om || !w->force || !w->torque) {
        sw_world_free(w);
        return NULL;
    }
    H c = w->client = CALL(0, h_v)();
    if (!c) { sw_world_free(w); return NULL; }
    submit(c, CALL(3, h_h)(c));  /* what pybullet.connect does after connecting */
    submit(c, CALL(4, h_h)(c));
    H cmd;
    if (options & 4) {
        cmd = CALL(35, h_h)(c);
        CALL(36, v_hs)(cmd, "tinyRendererPlugin");
        int plugin = CALL(37, i_h)(submit(c, cmd));
        if (plugin >= 0) {
            cmd = CALL(35, h_h)(c);
            CALL(38, v_hi)(cmd, plugin);
            submit(c, cmd);
        }
    }
    if (options & 2) {
        cmd = CALL(5, h_h)(c);
        CALL(6, i_hi)(cmd, 0);
        submit(c, cmd);
    }
    cmd = CALL(7, h_h)(c);
    CALL(8, i_hddd)(cmd, 0.0, 0.0, -gravity);
    submit(c, cmd);
    cmd = CALL(7, h_h)(c);
    CALL(9, i_hd)(cmd, dt);
    submit(c, cmd);
    cmd = CALL(7, h_h)(c);
    CALL(10, i_hi)(cmd, 0);
    submit(c, cmd);
    if (options & 1) {
        const double normal[3] = {0.0, 0.0, 1.0};
        cmd = CALL(11, h_h)(c);
        CALL(12, i_hpd)(cmd, normal, 0.0);
        int shape = CALL(13, i_h)(submit(c, cmd));
        if (shape < 0) { sw_world_free(w); return NULL; }
        const double zero[3] = {0.0, 0.0, 0.0}, unit[4] = {0.0, 0.0, 0.0, 1.0};
        cmd = CALL(14, h_h)(c);
        CALL(15, i_base)(cmd, 0.0, shape, -1, zero, unit, zero, unit);
        w->ground_id = CALL(16, i_h)(submit(c, cmd));
        if (w->ground_id < 0) { sw_world_free(w); return NULL; }
    }
    for (int i = 0; i < n; i++) {
        cmd = CALL(17, h_hs)(c, urdf);
        CALL(18, i_hi)(cmd, flags);
        CALL(19, i_hddd)(cmd, starts[3 * i], starts[3 * i + 1], starts[3 * i + 2]);
        CALL(20, i_hdddd)(cmd, 0.0, 0.0, 0.0, 1.0);
        int id = CALL(16, i_h)(submit(c, cmd));
        if (id < 0) { sw_world_free(w); return NULL; }
        w->ids[i] = id;
        cmd = CALL(21, h_h)(c);
        CALL(22, i_hid)(cmd, id, 0.0);
        CALL(23, i_hid)(cmd, id, 0.0);
        submit(c, cmd);
    }
    return w;
}

/* The body ids into ids (n); returns the ground plane's id (-1: none). */
int sw_world_bodies(world *w, int *ids)
{
    memcpy(ids, w->ids, w->n * sizeof(int));
    return w->ground_id;
}

/* Where the caller's state arrays are: `slots` consecutive (n, 3), (n, 3), (n, 3, 3),
   (n, 3) blocks; the wrench's constants (sw_wrench), motor state and disturbances. */
void sw_world_config(world *w, const double *consts, double *rpm, const double *dist,
                     double *pos, double *vel, double *rot, double *om, int slots)
{
    w->consts = consts; w->rpm = rpm; w->dist = dist;
    w->out_pos = pos; w->out_vel = vel; w->out_rot = rot; w->out_om = om;
    w->slots = slots;
}

/* Put body i at rest at xyz with heading yaw (pybullet's getQuaternionFromEuler of
   (0, 0, yaw), then resetBasePositionAndOrientation and resetBaseVelocity). */
int sw_world_place(world *w, int i, const double *xyz, double yaw)
{
    double phi = 0.0 / 2.0, the = 0.0 / 2.0, psi = yaw / 2.0;
    double q[4] = {
        sin(phi) * cos(the) * cos(psi) - cos(phi) * sin(the) * sin(psi),
        cos(phi) * sin(the) * cos(psi) + sin(phi) * cos(the) * sin(psi),
        cos(phi) * cos(the) * sin(psi) - sin(phi) * sin(the) * cos(psi),
        cos(phi) * cos(the) * cos(psi) + sin(phi) * sin(the) * sin(psi)};
    double len = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    for (int k = 0; k < 4; k++) q[k] /= len;
    H c = w->client;
    H cmd = CALL(24, h_hi)(c, w->ids[i]);
    CALL(25, i_hddd)(cmd, xyz[0], xyz[1], xyz[2]);
    CALL(26, i_hdddd)(cmd, q[0], q[1], q[2], q[3]);
    submit(c, cmd);
    const double zero[3] = {0.0, 0.0, 0.0};
    cmd = CALL(24, h_hi)(c, w->ids[i]);
    CALL(27, i_hp)(cmd, zero);
    CALL(28, i_hp)(cmd, zero);
    submit(c, cmd);
    return 0;
}

/* One body's state from PyBullet's q = (position, quaternion xyzw) and qd = (linear,
   angular velocity, world): position, velocity, rotation (quat_to_rotation) and body
   rates w^T R, as the Python path computes them from getBasePositionAndOrientation
   and getBaseVelocity. */
static void body_state(const double *q, const double *qd, double *P, double *V, double *R,
                       double *O)
{
    quat_rot(q + 3, R);
    for (int k = 0; k < 3; k++) { P[k] = q[k]; V[k] = qd[k]; }
    const double *om = qd + 3;
    for (int k = 0; k < 3; k++) O[k] = om[0] * R[k] + om[1] * R[3 + k] + om[2] * R[6 + k];
}

/* body_state for rows (n, 13) = (position, quaternion, velocity, angular velocity). */
void sw_states(int n, const double *rows, double *P, double *V, double *R, double *O)
{
    for (int i = 0; i < n; i++)
        body_state(rows + 13 * i, rows + 13 * i + 7, P + 3 * i, V + 3 * i, R + 9 * i, O + 3 * i);
}

/* Read every body's state (one request each) into slot `slot` and keep it as the
   wrench's input. */
int sw_world_read(world *w, int slot)
{
    if (slot < 0 || slot >= w->slots) return -2;
    int n = w->n;
    double *P = w->out_pos + 3 * n * slot, *V = w->out_vel + 3 * n * slot;
    double *RR = w->out_rot + 9 * n * slot, *O = w->out_om + 3 * n * slot;
    H c = w->client;
    for (int i = 0; i < n; i++) {
        const double *q = 0, *qd = 0;
        H st = submit(c, CALL(29, h_hi)(c, w->ids[i]));
        if (!CALL(30, i_state)(st, 0, 0, 0, 0, &q, &qd, 0) || !q || !qd) return -1;
        body_state(q, qd, P + 3 * i, V + 3 * i, RR + 9 * i, O + 3 * i);
    }
    memcpy(w->pos, P, 3 * n * sizeof(double));
    memcpy(w->vel, V, 3 * n * sizeof(double));
    memcpy(w->R, RR, 9 * n * sizeof(double));
    memcpy(w->om, O, 3 * n * sizeof(double));
    return 0;
}

/* One control period: the rotors' wrench under `command` (n, 4) rpm (sw_wrench, at
   the last state read), one external force (world frame, at the centre of mass) and
   one torque per body, stepSimulation, and the new state read into slot `slot`. */
int sw_world_step(world *w, const double *command, int has_dist, int slot)
{
    int n = w->n;
    H c = w->client;
    sw_wrench(n, w->consts, command, w->rpm, w->pos, w->vel, w->R, w->dist, has_dist,
              w->force, w->torque);
    const int world_frame = 2; /* EF_WORLD_FRAME */
    for (int i = 0; i < n; i++) {
        H cmd = CALL(31, h_h)(c);
        CALL(32, v_force)(cmd, w->ids[i], -1, w->force + 3 * i, w->pos + 3 * i, world_frame);
        submit(c, cmd);
        cmd = CALL(31, h_h)(c);
        CALL(33, v_torque)(cmd, w->ids[i], -1, w->torque + 3 * i, world_frame);
        submit(c, cmd);
    }
    submit(c, CALL(34, h_h)(c));
    return sw_world_read(w, slot);
}
"""
