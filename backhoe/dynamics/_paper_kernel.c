/*
 * The batched loop of method "paper": eq. (43) of Patel & Prajapati (2014),
 *
 *     tau = M(θ) θ̈ + H(θ, θ̇) θ̇ + G(θ) - Jᵀ(θ) F,        joints 2, 3, 4,
 *
 * for n states, one pass over the states with nothing in memory between the
 * steps of a state.  The formulas are not written here: every entry of M, of
 * P, Q, R (which H is made of), of G and of the teeth Jacobian J is a fixed
 * combination of a few trig terms, and the coefficients of those
 * combinations are read off the printed functions of
 * backhoe/paper/closed_form.py (backhoe/paper/coefficients.py) and passed
 * in.  This file only applies them, as the numpy path of coefficients.py
 * does where this loop is not built (it is an optional extension):
 *
 *   relative terms  r = (1, cos θ3, cos θ4, cos θ34, sin θ3, sin θ4, sin θ34)
 *   absolute terms  b = (1, cos θ2, cos θ23, cos θ234, sin θ2, sin θ23, sin θ234)
 *   velocity products p = (θ̇2², θ̇3², θ̇4², θ̇2 θ̇3, θ̇3 θ̇4, θ̇4 θ̇2)
 *
 *   relative (12 x 7):  row 3j + i is M[i][j] on r (j = 0..2), rows 9..11 P, Q, R
 *   load     (3 x 21):  row i is G_i on b, then -J_forward[i] on b, then -J_up[i] on b
 *                       (J of the teeth: forward and up components in the boom plane)
 *   velocity (9 x 6):   row 3f + i on p is the part of (H θ̇)_i that multiplies (P, Q, R)_f
 *
 *   tau_i = Σ_j M[i][j] θ̈_j + Σ_f (P, Q, R)_f (velocity[3f + i] · p)
 *         + Σ_k (load[i][k] + load[i][7 + k] F_forward + load[i][14 + k] F_up) b_k
 *
 * cos and sin come from t = tan(θ/2), computed by numpy before the call
 * (SIMD there, one element at a time in libm): cos = 2/(1 + t²) - 1,
 * sin = 2t/(1 + t²).  F_forward = cos ψ F_x + sin ψ F_y, ψ the swing angle.
 *
 * Arrays are C-contiguous float64, one row per state, as the public API
 * holds them (swing first):
 *   half_tan (n, 4): tan(q/2);  v, a (n, 4): the swing's entries are not read;
 *   force (n, 3): F_x, F_y, F_z in the world frame;
 *   tau (n, 4), written: the swing's 0, then joints 2, 3, 4.
 * mass_matrix() applies the first 9 rows of `relative` alone: m (n, 4, 4),
 * written, the swing's row and column 0.
 *
 * The inner loops have fixed lengths and are unrolled, so that the compiler
 * vectorises the loop over the states; on x86-64 Linux the function is
 * compiled for AVX-512, AVX2 and the baseline and the best is picked at load.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>

#if defined(__GNUC__) && defined(__x86_64__) && defined(__linux__)
#define TARGETS __attribute__((target_clones("avx512f", "avx2", "default")))
#else
#define TARGETS
#endif

#define UNROLL _Pragma("GCC unroll 16")

/* cos and sin of an angle from t = tan(angle/2). */
static inline void
cos_sin(double t, double *c, double *s)
{
    double scale = 2.0 / (1.0 + t * t);
    *c = scale - 1.0;
    *s = t * scale;
}

/* The relative terms r = (1, cos θ3, cos θ4, cos θ34, sin θ3, sin θ4, sin θ34) from tan(θ3/2), tan(θ4/2). */
static inline void
relative_terms(double t3, double t4, double r[7])
{
    double c3, s3, c4, s4;
    cos_sin(t3, &c3, &s3);
    cos_sin(t4, &c4, &s4);
    r[0] = 1.0; r[1] = c3; r[2] = c4; r[3] = c3 * c4 - s3 * s4;
    r[4] = s3; r[5] = s4; r[6] = s3 * c4 + c3 * s4;
}

TARGETS static void
closed_form_tau(Py_ssize_t n, const double *restrict half_tan, const double *restrict v,
                const double *restrict a, const double *restrict force,
                const double *restrict relative, const double *restrict load,
                const double *restrict velocity, double *restrict tau)
{
    for (Py_ssize_t k = 0; k < n; ++k) {
        double r[7], c_swing, s_swing, c2, s2;
        relative_terms(half_tan[4 * k + 2], half_tan[4 * k + 3], r);
        cos_sin(half_tan[4 * k], &c_swing, &s_swing);
        cos_sin(half_tan[4 * k + 1], &c2, &s2);
        double c3 = r[1], c4 = r[2], s3 = r[4], s4 = r[5];
        double c23 = c2 * c3 - s2 * s3, s23 = s2 * c3 + c2 * s3;
        double b[7] = {1.0, c2, c23, c23 * c4 - s23 * s4, s2, s23, s23 * c4 + c23 * s4};

        double f_forward = c_swing * force[3 * k] + s_swing * force[3 * k + 1], f_up = force[3 * k + 2];
        double d2 = v[4 * k + 1], d3 = v[4 * k + 2], d4 = v[4 * k + 3];
        double p[6] = {d2 * d2, d3 * d3, d4 * d4, d2 * d3, d3 * d4, d4 * d2};

        double m_pqr[12];                        /* M[:, 0], M[:, 1], M[:, 2], P, Q, R */
        UNROLL for (int i = 0; i < 12; ++i) {
            double sum = 0.0;
            UNROLL for (int j = 0; j < 7; ++j) sum += relative[7 * i + j] * r[j];
            m_pqr[i] = sum;
        }
        tau[4 * k] = 0.0;                        /* the swing: no equation in the paper */
        UNROLL for (int i = 0; i < 3; ++i) {
            double sum = 0.0;
            UNROLL for (int j = 0; j < 7; ++j)      /* G - Jᵀ F */
                sum += (load[21 * i + j] + load[21 * i + 7 + j] * f_forward
                        + load[21 * i + 14 + j] * f_up) * b[j];
            UNROLL for (int j = 0; j < 3; ++j)      /* M θ̈ */
                sum += m_pqr[3 * j + i] * a[4 * k + 1 + j];
            UNROLL for (int f = 0; f < 3; ++f) {    /* H θ̇ */
                double part = 0.0;
                UNROLL for (int j = 0; j < 6; ++j) part += velocity[6 * (3 * f + i) + j] * p[j];
                sum += m_pqr[9 + f] * part;
            }
            tau[4 * k + 1 + i] = sum;
        }
    }
}

TARGETS static void
closed_form_mass_matrix(Py_ssize_t n, const double *restrict half_tan, const double *restrict relative,
                        double *restrict m)
{
    for (Py_ssize_t k = 0; k < n; ++k) {
        double r[7];
        relative_terms(half_tan[4 * k + 2], half_tan[4 * k + 3], r);
        UNROLL for (int j = 0; j < 4; ++j) m[16 * k + j] = m[16 * k + 4 * j] = 0.0;
        UNROLL for (int i = 0; i < 3; ++i) {
            UNROLL for (int j = 0; j < 3; ++j) {
                double sum = 0.0;
                UNROLL for (int t = 0; t < 7; ++t) sum += relative[7 * (3 * j + i) + t] * r[t];
                m[16 * k + 4 * (1 + i) + 1 + j] = sum;
            }
        }
    }
}

/* A C-contiguous float64 buffer of `count` elements from `object`, else a Python error. */
static int
get_doubles(PyObject *object, Py_buffer *view, Py_ssize_t count, int writable, const char *name)
{
    int flags = PyBUF_C_CONTIGUOUS | PyBUF_FORMAT | (writable ? PyBUF_WRITABLE : 0);
    if (PyObject_GetBuffer(object, view, flags) < 0)
        return -1;
    if (view->itemsize != sizeof(double) || view->format == NULL || strcmp(view->format, "d") != 0
        || view->len != count * (Py_ssize_t)sizeof(double)) {
        PyErr_Format(PyExc_ValueError, "%s: expected %zd contiguous float64 values, got %zd bytes "
                     "of format '%s'", name, count, view->len, view->format ? view->format : "B");
        PyBuffer_Release(view);
        return -1;
    }
    return 0;
}

/* The arguments of a function of this module: the last one is the output; an
 * argument has per_state[i] values for each of n states (n read off the
 * output) or, if per_state[i] is 0, fixed[i] values. */
#define MAX_ARGS 8
typedef struct {
    const char *function;
    int count;
    const char *names[MAX_ARGS];
    Py_ssize_t per_state[MAX_ARGS];
    Py_ssize_t fixed[MAX_ARGS];
} Signature;

static const Signature TAU = {"tau", 8,
    {"half_tan", "v", "a", "force", "relative", "load", "velocity", "tau"},
    {4, 4, 4, 3, 0, 0, 0, 4}, {0, 0, 0, 0, 12 * 7, 3 * 21, 9 * 6, 0}};
static const Signature MASS_MATRIX = {"mass_matrix", 3,
    {"half_tan", "relative", "m"}, {4, 0, 16}, {0, 12 * 7, 0}};

/* The buffers of `args` checked against `sig`, and n; -1 with a Python error. */
static Py_ssize_t
get_arguments(const Signature *sig, PyObject *const *args, Py_ssize_t nargs, Py_buffer *views)
{
    if (nargs != sig->count) {
        PyErr_Format(PyExc_TypeError, "%s() takes %d arguments (%zd given)", sig->function, sig->count, nargs);
        return -1;
    }
    Py_buffer out;
    if (PyObject_GetBuffer(args[sig->count - 1], &out, PyBUF_SIMPLE) < 0)
        return -1;
    Py_ssize_t n = out.len / (sig->per_state[sig->count - 1] * (Py_ssize_t)sizeof(double));
    PyBuffer_Release(&out);
    for (int i = 0; i < sig->count; ++i) {
        Py_ssize_t count = sig->per_state[i] ? sig->per_state[i] * n : sig->fixed[i];
        if (get_doubles(args[i], &views[i], count, i == sig->count - 1, sig->names[i]) < 0) {
            while (i-- > 0)
                PyBuffer_Release(&views[i]);
            return -1;
        }
    }
    return n;
}

static void
release(const Signature *sig, Py_buffer *views)
{
    for (int i = 0; i < sig->count; ++i)
        PyBuffer_Release(&views[i]);
}

static PyObject *
tau(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    Py_buffer v[MAX_ARGS];
    Py_ssize_t n = get_arguments(&TAU, args, nargs, v);
    if (n < 0)
        return NULL;
    Py_BEGIN_ALLOW_THREADS
    closed_form_tau(n, v[0].buf, v[1].buf, v[2].buf, v[3].buf, v[4].buf, v[5].buf, v[6].buf, v[7].buf);
    Py_END_ALLOW_THREADS
    release(&TAU, v);
    Py_RETURN_NONE;
}

static PyObject *
mass_matrix(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    Py_buffer v[MAX_ARGS];
    Py_ssize_t n = get_arguments(&MASS_MATRIX, args, nargs, v);
    if (n < 0)
        return NULL;
    Py_BEGIN_ALLOW_THREADS
    closed_form_mass_matrix(n, v[0].buf, v[1].buf, v[2].buf);
    Py_END_ALLOW_THREADS
    release(&MASS_MATRIX, v);
    Py_RETURN_NONE;
}

static PyMethodDef methods[] = {
    {"tau", (PyCFunction)(void (*)(void))tau, METH_FASTCALL,
     "tau(half_tan, v, a, force, relative, load, velocity, tau)\n\n"
     "Eq. (43) for n states into tau (n, 4); see the comment at the top of _paper_kernel.c."},
    {"mass_matrix", (PyCFunction)(void (*)(void))mass_matrix, METH_FASTCALL,
     "mass_matrix(half_tan, relative, m)\n\n"
     "M for n states into m (n, 4, 4), swing row and column 0; see the comment at the top of _paper_kernel.c."},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {
    PyModuleDef_HEAD_INIT, "_paper_kernel",
    "The compiled loop of method 'paper' (applies the coefficients of the printed closed form).",
    -1, methods, NULL, NULL, NULL, NULL,
};

PyMODINIT_FUNC
PyInit__paper_kernel(void)
{
    return PyModule_Create(&module);
}
