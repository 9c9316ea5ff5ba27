/* adaptive.c - adaptive integrators of the composed closed loop: embedded explicit Runge-Kutta pairs with dense
 * output, SciPy's variable-order BDF, and DOP853 switching to BDF; their entry points.
 *
 * Part of the pendulum package; pendulum/simulation/_adaptive.py compiles it.  It is not compiled alone:
 * the Python side writes one translation unit made of
 *
 *   1. the C that casadi.CodeGenerator emits for the closed loop f(x, u(x)) of
 *      pendulum.model.closed_loop_of and for its control force, as the functions
 *          pendulum_rhs:(state[NX], gains[NG], params[NP]) -> (state_dot[NX]),
 *          pendulum_force:(state[NX], gains[NG], params[NP]) -> (u),
 *          pendulum_jac:(state[NX], gains[NG], params[NP]) -> (J[NX x NX], dense, column-major),
 *   2. their sizes as the macros PENDULUM_NX, PENDULUM_SZ_ARG, PENDULUM_SZ_RES, PENDULUM_SZ_IW and
 *      PENDULUM_SZ_W (the largest of the three Functions), the indices PENDULUM_IX and PENDULUM_IXDOT of
 *      the cart position and velocity in the state, and the codes METHOD_<name> and STATUS_<name>, generated
 *      from the tuples ADAPTIVE_METHODS and RUN_STATUSES (so that C and Python cannot disagree on them),
 *   3. this file, with each of its lines `#include "adaptive_<part>.c"` below replaced by that file (under a
 *      #line directive, so that the compiler names the part it reports on),
 *
 * compiles it into one shared library and calls it through ctypes, at one entry point: pendulum_adaptive_call,
 * which takes every argument in one block of 8-byte slots (their indices ARG_<name>, generated too).
 *
 * Design (diffrax's and solve_ivp's): an explicit method is a Butcher tableau held as data, its stepping loop
 * is written once and the step-size controller is separate; BDF has its own step; every method ends an
 * accepted step through one function (accept_step, adaptive_events.c) that reads the step's dense output, in
 * one of two polynomial forms, for the output times, the track's edge and the trace.  The parts, in the order
 * of the translation unit:
 *
 *   adaptive_run.c       one run and a batch: the closed loop as called, the run state, start (SciPy's first
 *                        step), the tests before an attempt, the results, the loop over runs one at a time
 *   adaptive_dense.c     the dense output of a step; the outputs and the trace rows read from it
 *   adaptive_events.c    the track's edge (located inside a step), non-finite and runaway states; accept_step
 *   adaptive_tableaux.c  DOPRI5 and DOP853 as data
 *   adaptive_rk.c        the stepping loop of the explicit pairs, in lanes, and their step-size control
 *   adaptive_bdf.c       SciPy's BDF
 *   adaptive_auto.c      DOP853 switching to BDF and back
 *
 * Methods
 *   DOPRI5  Dormand-Prince 5(4) with its continuous extension of order 4 (SciPy's RK45), PI step control.
 *   DOP853  Dormand-Prince 8(5,3) with its dense output of order 7 (SciPy's DOP853).
 *   BDF     SciPy's BDF from t0 to the end, orders 1 to 5, with the exact Jacobian pendulum_jac.
 *   AUTO    DOP853 while the problem is not stiff, BDF (at tighter tolerances) where it is.
 * rtol and atol mean what they mean in scipy.integrate.solve_ivp.  Output times are hit by dense output,
 * never by stepping to them; only the end time is stepped to.
 *
 * A run stops early, with its status, when
 *   its state or derivative is non-finite and no smaller step avoids it    STATUS_NON_FINITE
 *   |x - x_ref| or |xdot| exceeds `runaway` after an accepted step         STATUS_RUNAWAY
 *   max_steps steps (accepted and rejected) were taken                     STATUS_MAX_STEPS
 *   the step fell below 10 units in the last place of t (SciPy's floor)    STATUS_STEP_TOO_SMALL
 *   the cart left the track, |x| > x_max (at t0 or inside a step)          STATUS_OFF_TRACK
 * and its outputs after the time it reached are NaN; `final` holds its state at that time.
 *
 * Batches: every run has its own step size.  Runs are spread over threads with OpenMP (dynamically, in
 * chunks); DOPRI5 and DOP853 step up to PENDULUM_MAX_LANES runs of a thread in lockstep, BDF and AUTO one run
 * at a time.  A run's arithmetic does not depend on its lane, its neighbours or the thread count: batch
 * results equal single runs.  Compile without -ffast-math (NaN and inf must propagate) and with
 * -ffp-contract=off.
 */

#include <float.h>
#include <math.h>
#include <stddef.h>
#include <stdint.h>
#ifdef _OPENMP
#include <omp.h>
#endif

#include "adaptive_run.c"
#include "adaptive_dense.c"
#include "adaptive_events.c"
#include "adaptive_tableaux.c"
#include "adaptive_rk.c"
#include "adaptive_bdf.c"
#include "adaptive_auto.c"

/* 1 if compiled with OpenMP, else 0 (then runs are integrated one after the other). */
EXPORT int pendulum_adaptive_openmp(void) {
#ifdef _OPENMP
    return 1;
#else
    return 0;
#endif
}

/* The default PI coefficient beta of a method (0 for BDF, which has SciPy's own step control; -1 for an
 * unknown method). */
EXPORT double pendulum_adaptive_beta(int method) {
    switch (method) {
    case METHOD_DOPRI5:
        return DOPRI5.beta;
    case METHOD_DOP853:
    case METHOD_AUTO:
        return DOP853.beta;
    case METHOD_BDF:
        return 0.0;
    default:
        return -1.0;
    }
}

/* Integrate n_runs runs from t0 through the output times t_out[0..n_out-1] by method `method` (METHOD_*).
 * Row r of x0, gains, params and x_ref is at r times its stride (0: one row shared by all runs); x_max is
 * the track's half-length (INFINITY: no track); safety, min_factor, max_factor and beta are the step-size
 * controller of DOPRI5 and DOP853 (BDF has SciPy's own).  Writes out (n_runs, n_out, NX), status (n_runs),
 * stats (n_runs, 4: accepted steps, rejected steps, evaluations of f, evaluations of the Jacobian), t_reached
 * (n_runs) and final (n_runs, NX: the state at t_reached).  trace (trace_capacity, NX + 2) or NULL receives,
 * for a single run, trace_samples rows (t, y, order) for each accepted step (trace_step, adaptive_dense.c).
 * Returns 0, -1 for an unknown method, -2 for a bad argument.  Called through pendulum_adaptive_call. */
static int pendulum_adaptive_run(int method, int64_t n_runs, const double *x0, int64_t x0_stride, const double *gains,
                                 int64_t gains_stride, const double *params, int64_t params_stride,
                                 const double *x_ref, int64_t x_ref_stride, double runaway, double x_max, double t0,
                                 const double *t_out, int64_t n_out, double rtol, double atol, int64_t max_steps,
                                 double safety, double min_factor, double max_factor, double beta, int threads,
                                 int lanes, int64_t chunk, double *out, int64_t *status, int64_t *stats,
                                 double *t_reached, double *final, double *trace, int64_t trace_capacity,
                                 int trace_samples) {
    if (method != METHOD_DOPRI5 && method != METHOD_DOP853 && method != METHOD_BDF && method != METHOD_AUTO)
        return -1;
    if (n_runs < 0 || n_out < 1 || lanes < 1 || lanes > PENDULUM_MAX_LANES || chunk < 1) return -2;
    if (!(x_max > 0.0) || trace_capacity < 0 || trace_samples < 1) return -2;
    const tableau *T = method == METHOD_DOPRI5 ? &DOPRI5 : &DOP853;
    const problem P = {
        .t_out = t_out, .n_out = n_out, .t0 = t0, .t_end = t_out[n_out - 1], .rtol = rtol, .atol = atol,
        .runaway = runaway, .x_max = x_max, .max_steps = max_steps, .ctl = {safety, min_factor, max_factor, beta},
        .alpha = 1.0 / (T->error_order + 1) - T->beta_weight * beta,
        .bdf = method == METHOD_AUTO ? auto_bdf_tolerances(rtol, atol) : bdf_tolerances_of(rtol, atol),
    };
    const batch B = {n_runs, x0, gains, params, x_ref, x0_stride, gains_stride, params_stride, x_ref_stride,
                     out, t_reached, final, trace, status, stats, trace_capacity, trace_samples};
    int64_t counter = 0;
    if (threads < 1) threads = 1;
    if (threads > n_runs) threads = (int)MAX(n_runs, 1);
#ifdef _OPENMP
#pragma omp parallel num_threads(threads) if (threads > 1)
#endif
    {
        if (method == METHOD_DOPRI5)
            runs_dopri5(&P, &B, lanes, &counter, chunk);
        else if (method == METHOD_DOP853)
            runs_dop853(&P, &B, lanes, &counter, chunk);
        else if (method == METHOD_BDF)
            runs_in_turn(&P, &B, 1, integrate_bdf, &counter, chunk); /* SciPy's first step for BDF's order 1 */
        else
            runs_in_turn(&P, &B, DOP853.error_order, integrate_auto, &counter, chunk);
    }
    return 0;
}

/* pendulum_adaptive_run with its arguments in one block of 8-byte slots: first the ARG_N_REALS doubles at the
 * indices ARG_<name> of the tuple _CALL_REALS, then the integers and addresses (int64) at the indices of
 * _CALL_INTS (pendulum/simulation/_adaptive.py, which generates both sets of indices).  The one entry point the
 * Python side calls: ctypes converts each argument of a call for about 0.2 us, and a single run would otherwise
 * pay for 33 of them.  Returns what pendulum_adaptive_run returns. */
EXPORT int pendulum_adaptive_call(const void *block) {
    const double *r = (const double *)block;
    const int64_t *k = (const int64_t *)block + ARG_N_REALS;
#define ADDRESS(type, name) ((type)(intptr_t)k[ARG_##name])
    return pendulum_adaptive_run(
        (int)k[ARG_METHOD], k[ARG_N_RUNS], ADDRESS(const double *, X0), k[ARG_X0_STRIDE],
        ADDRESS(const double *, GAINS), k[ARG_GAINS_STRIDE], ADDRESS(const double *, PARAMS), k[ARG_PARAMS_STRIDE],
        ADDRESS(const double *, X_REF), k[ARG_X_REF_STRIDE], r[ARG_RUNAWAY], r[ARG_X_MAX], r[ARG_T0],
        ADDRESS(const double *, T_OUT), k[ARG_N_OUT], r[ARG_RTOL], r[ARG_ATOL], k[ARG_MAX_STEPS], r[ARG_SAFETY],
        r[ARG_MIN_FACTOR], r[ARG_MAX_FACTOR], r[ARG_BETA], (int)k[ARG_THREADS], (int)k[ARG_LANES], k[ARG_CHUNK],
        ADDRESS(double *, OUT), ADDRESS(int64_t *, STATUS), ADDRESS(int64_t *, STATS), ADDRESS(double *, T_REACHED),
        ADDRESS(double *, FINAL), ADDRESS(double *, TRACE), k[ARG_TRACE_CAPACITY], (int)k[ARG_TRACE_SAMPLES]);
#undef ADDRESS
}

/* The control force at n states (n, NX) into u (n), for the outputs of a run.  Returns 0. */
EXPORT int pendulum_adaptive_force(int64_t n, const double *states, const double *gains, const double *params,
                                   double *u) {
    const casadi_real *arg[PENDULUM_SZ_ARG];
    casadi_real *res[PENDULUM_SZ_RES];
    casadi_int iw[PENDULUM_SZ_IW + 1];
    casadi_real w[PENDULUM_SZ_W + 1];
    arg[1] = gains;
    arg[2] = params;
    for (int64_t k = 0; k < n; ++k) {
        arg[0] = states + k * NX;
        res[0] = u + k;
        pendulum_force(arg, res, iw, w, 0);
    }
    return 0;
}

/* One step of an explicit pair (adaptive_rk.c's one_step), for tests.  Returns 0, or -1 for another method. */
EXPORT int pendulum_adaptive_step(int method, const double *y, const double *gains, const double *params, double h,
                                  double rtol, double atol, const double *theta, int64_t n_theta, double *y_new,
                                  double *err, double *dense) {
    if (method == METHOD_DOPRI5)
        one_step(&DOPRI5, y, gains, params, h, rtol, atol, theta, n_theta, y_new, err, dense);
    else if (method == METHOD_DOP853)
        one_step(&DOP853, y, gains, params, h, rtol, atol, theta, n_theta, y_new, err, dense);
    else
        return -1;
    return 0;
}
