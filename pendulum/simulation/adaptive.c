/* adaptive.c - embedded explicit Runge-Kutta pairs with dense output, and BDF for the stiff stretches of AUTO,
 * for the composed closed loop.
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
 *      PENDULUM_SZ_W (the largest of the three Functions), and the indices PENDULUM_IX and
 *      PENDULUM_IXDOT of the cart position and velocity in the state,
 *   3. this file,
 *
 * compiles it into one shared library and calls it through ctypes.
 *
 * Design (diffrax's): a method is a Butcher tableau held as data (struct tableau); the stepping loop is
 * written once (attempt, conclude, integrate_runs) and the step-size controller is separate
 * (struct controller, step_factor).
 *
 * Methods
 *   DOPRI5  Dormand-Prince 5(4), 7 stages with FSAL, and its continuous extension of order 4 (Hairer,
 *           Norsett & Wanner, Solving Ordinary Differential Equations I, 2nd ed., Sec. II.5-II.6, and
 *           dopri5.f; the same interpolant as SciPy's RK45).
 *   DOP853  Dormand-Prince 8(5,3), 12 stages + FSAL, and its dense output of order 7 from 3 extra
 *           stages (Hairer's dop853.f; coefficients as transcribed in SciPy's dop853_coefficients.py).
 *   AUTO    DOP853 while the problem is not stiff, SciPy's variable-order BDF where it is (see "BDF" and "AUTO"
 *           below): the closed loop's upright mode of -113 1/s limits explicit steps by stability once
 *           the pendulum is up.
 *
 * The dense outputs of both pairs are evaluated in Hairer's form
 *   y(t + theta h) = y + theta (F0 + (1 - theta) (F1 + theta (F2 + (1 - theta) (F3 + ...)))),
 *   F0 = y_new - y,  F1 = h K0 - F0,  F2 = 2 F0 - h (K0 + K_s),  F(3 + r) = h sum_j d[r][j] K_j;
 * BDF's as y + theta (F0 + theta (F1 + ...)) (tableau.monomial_dense), with the same code.
 * The step control below is that of the explicit pairs; BDF has SciPy's own (see "BDF").
 *
 * Step control follows SciPy's solve_ivp: the error norm is the RMS over the components of
 * err / (atol + rtol max(|y|, |y_new|)) (DOP853: the 5th-order estimate corrected by the 3rd-order one,
 * as in dop853.f); a step is accepted when the norm is below 1; the next step is the step times
 * safety * err^(-alpha) * err_old^beta within [min_factor, max_factor], alpha = 1/(q + 1) - w beta
 * (the PI controller of dopri5.f, w = 0.75, and of dop853.f, w = 0.2; beta = 0 is SciPy's controller), it does not grow right after a
 * rejection, and the first step is chosen as in SciPy's select_initial_step.  Output times are hit by
 * dense output, never by stepping to them; only the end time is stepped to.
 *
 * A run stops early, with its status, when
 *   its state or derivative is non-finite and no smaller step avoids it    STATUS_NONFINITE
 *   |x - x_ref| or |xdot| exceeds `runaway` after an accepted step         STATUS_RUNAWAY
 *   max_steps steps (accepted and rejected) were taken                     STATUS_MAX_STEPS
 *   the step fell below 10 units in the last place of t (SciPy's floor)    STATUS_STEP_TOO_SMALL
 *   the cart left the track, |x| > x_max (at t0 or inside a step)          STATUS_OFF_TRACK
 * and its outputs after the time it reached are NaN; `final` holds its state at that time.
 *
 * The track (x_max = INFINITY: none; the test costs one predictable branch per accepted step).  After an
 * accepted step from (t, y) to (t_new, y_new), the step is searched for a crossing of |x| = x_max when
 * |x_new| > x_max, or when the cubic Hermite bound max(|x|, |x_new|) + 4/27 h (|xdot| + |xdot_new|) of x
 * over the step, taken with a safety factor of 3, reaches x_max.  The search evaluates x by the step's
 * dense output at the 7 interior points theta = k/8 and takes y_new at theta = 1; the first of these
 * points beyond the track brackets the crossing with the point before it, and the Illinois method (regula
 * falsi) on s x(theta) - x_max, s the side crossed, narrows the bracket to 2^-50 of the step (so the event
 * time is found to about 1e-15 of the step, far below the error of the dense output itself).  Guaranteed:
 * a crossing is found whenever the dense output of x is beyond the track at the end of a step or at one of
 * those interior points; an excursion that leaves and re-enters the track between two neighbouring points
 * (within 1/8 of a step) is not seen.  An off-track run gets the outputs up to the event time by dense
 * output as usual; its t_reached is the event time, and its final state the dense output there, on the edge
 * of the track (|x| = x_max to the rounding of the root).  A run that starts off the track stops at t0.
 *
 * Batches: every run has its own step size.  Runs are spread over threads with OpenMP (dynamically, in
 * chunks), and each thread integrates up to PENDULUM_MAX_LANES runs in lockstep, one step attempt of each
 * per round, so that the evaluations of independent runs overlap in the processor.  A run's arithmetic
 * does not depend on its lane, its neighbours or the thread count: batch results equal single runs.
 * Compile without -ffast-math (NaN and inf must propagate) and with -ffp-contract=off.
 */

#include <float.h>
#include <math.h>
#include <stddef.h>
#include <stdint.h>
#ifdef _OPENMP
#include <omp.h>
#endif

#define NX PENDULUM_NX
#define MAX_STAGES 16
#define MAX_DENSE_TERMS 7
#define PENDULUM_MAX_LANES 8
#define BDF_MAX_ORDER 5
#define LOG_MIN_ERR_OLD (-9.210340371976184) /* log(1e-4): dopri5.f's floor of the previous error */
#define EXPORT __attribute__((visibility("default")))
/* complete unrolling of the loops over stages, so that the tableau's coefficients become constants */
#define UNROLL _Pragma("GCC unroll 16")
/* max and min that the compiler inlines (fmax and fmin are library calls); NaN in b gives b */
#define MAX(a, b) ((a) > (b) ? (a) : (b))
#define MIN(a, b) ((a) < (b) ? (a) : (b))

enum {
    STATUS_OK = 0,
    STATUS_NONFINITE = 1,
    STATUS_RUNAWAY = 2,
    STATUS_MAX_STEPS = 3,
    STATUS_STEP_TOO_SMALL = 4,
    STATUS_OFF_TRACK = 5
};

enum { METHOD_DOPRI5 = 0, METHOD_DOP853 = 1, METHOD_AUTO = 2 };

/* An explicit embedded pair with FSAL and dense output.  Stage j is K[j]: K[0] = f(y), K[1..s-1] the
 * stages with nodes c[j] and rows a[j], K[s] = f(y_new) (the first stage of the next step), and
 * K[s+1 .. s+dense_stages] the extra stages of the dense output (rows a[j], nodes c[j]).  The
 * system is autonomous, so the nodes c document the method but are not used. */
typedef struct {
    int stages;            /* s */
    int dense_stages;      /* extra stages, evaluated only for steps that hold an output time */
    int dense_rows;        /* rows of d: the terms F3.. of the dense output */
    int error_order;       /* q: the order of the error estimate; the local error ~ h^(q + 1) */
    int two_estimates;     /* 1: the error norm combines the estimates e and e3 as dop853.f does */
    int monomial_dense;    /* 1: the dense output is y + theta (F0 + theta (F1 + theta (F2 + ...))) instead */
    double beta;           /* default beta of the PI step-size controller */
    double beta_weight;    /* w of alpha = 1/(q + 1) - w beta (Hairer's codes: 0.75 in dopri5.f, 0.2 in dop853.f) */
    double c[MAX_STAGES];
    double a[MAX_STAGES][MAX_STAGES];
    double b[MAX_STAGES];  /* y_new = y + h sum_j b[j] K[j], j < s */
    double e[MAX_STAGES];  /* error estimate h sum_j e[j] K[j], j <= s */
    double e3[MAX_STAGES]; /* second error estimate (two_estimates only) */
    double d[MAX_DENSE_TERMS - 3][MAX_STAGES];
} tableau;

/* Dormand-Prince 5(4): c, a, b, e of SciPy's RK45; d of dopri5.f's dense output. */
static const tableau DOPRI5 = {
    .stages = 6,
    .dense_stages = 0,
    .dense_rows = 1,
    .error_order = 4,
    .two_estimates = 0,
    .beta = 0.04,
    .beta_weight = 0.75,
    .c = {0.0, 1.0 / 5, 3.0 / 10, 4.0 / 5, 8.0 / 9, 1.0},
    .a = {
        [1] = {1.0 / 5},
        [2] = {3.0 / 40, 9.0 / 40},
        [3] = {44.0 / 45, -56.0 / 15, 32.0 / 9},
        [4] = {19372.0 / 6561, -25360.0 / 2187, 64448.0 / 6561, -212.0 / 729},
        [5] = {9017.0 / 3168, -355.0 / 33, 46732.0 / 5247, 49.0 / 176, -5103.0 / 18656},
    },
    .b = {35.0 / 384, 0.0, 500.0 / 1113, 125.0 / 192, -2187.0 / 6784, 11.0 / 84},
    .e = {-71.0 / 57600, 0.0, 71.0 / 16695, -71.0 / 1920, 17253.0 / 339200, -22.0 / 525, 1.0 / 40},
    .d = {
        {-12715105075.0 / 11282082432.0, 0.0, 87487479700.0 / 32700410799.0, -10690763975.0 / 1880347072.0,
         701980252875.0 / 199316789632.0, -1453857185.0 / 822651844.0, 69997945.0 / 29380423.0},
    },
};

/* Dormand-Prince 8(5,3) with its 7th-order dense output (dop853.f, as in SciPy's dop853_coefficients.py:
 * b is row 12 of its A, e is its E5, e3 its E3, rows 13-15 of a and d its dense-output coefficients). */
static const tableau DOP853 = {
    .stages = 12,
    .dense_stages = 3,
    .dense_rows = 4,
    .error_order = 7,
    .two_estimates = 1,
    .beta = 0.0,
    .beta_weight = 0.2,
    .c = {0.0, 0.526001519587677318785587544488e-01, 0.789002279381515978178381316732e-01,
        0.118350341907227396726757197510, 0.281649658092772603273242802490, 0.333333333333333333333333333333,
        0.25, 0.307692307692307692307692307692, 0.651282051282051282051282051282, 0.6,
        0.857142857142857142857142857142, 1.0, 1.0, 0.1, 0.2, 0.777777777777777777777777777778},
    .a = {
        [1] = {[0] = 5.26001519587677318785587544488e-2},
        [2] = {[0] = 1.97250569845378994544595329183e-2, [1] = 5.91751709536136983633785987549e-2},
        [3] = {[0] = 2.95875854768068491816892993775e-2, [2] = 8.87627564304205475450678981324e-2},
        [4] = {[0] = 2.41365134159266685502369798665e-1, [2] = -8.84549479328286085344864962717e-1,
            [3] = 9.24834003261792003115737966543e-1},
        [5] = {[0] = 3.7037037037037037037037037037e-2, [3] = 1.70828608729473871279604482173e-1,
            [4] = 1.25467687566822425016691814123e-1},
        [6] = {[0] = 3.7109375e-2, [3] = 1.70252211019544039314978060272e-1,
            [4] = 6.02165389804559606850219397283e-2, [5] = -1.7578125e-2},
        [7] = {[0] = 3.70920001185047927108779319836e-2, [3] = 1.70383925712239993810214054705e-1,
            [4] = 1.07262030446373284651809199168e-1, [5] = -1.53194377486244017527936158236e-2,
            [6] = 8.27378916381402288758473766002e-3},
        [8] = {[0] = 6.24110958716075717114429577812e-1, [3] = -3.36089262944694129406857109825,
            [4] = -8.68219346841726006818189891453e-1, [5] = 2.75920996994467083049415600797e1,
            [6] = 2.01540675504778934086186788979e1, [7] = -4.34898841810699588477366255144e1},
        [9] = {[0] = 4.77662536438264365890433908527e-1, [3] = -2.48811461997166764192642586468,
            [4] = -5.90290826836842996371446475743e-1, [5] = 2.12300514481811942347288949897e1,
            [6] = 1.52792336328824235832596922938e1, [7] = -3.32882109689848629194453265587e1,
            [8] = -2.03312017085086261358222928593e-2},
        [10] = {[0] = -9.3714243008598732571704021658e-1, [3] = 5.18637242884406370830023853209,
            [4] = 1.09143734899672957818500254654, [5] = -8.14978701074692612513997267357,
            [6] = -1.85200656599969598641566180701e1, [7] = 2.27394870993505042818970056734e1,
            [8] = 2.49360555267965238987089396762, [9] = -3.0467644718982195003823669022},
        [11] = {[0] = 2.27331014751653820792359768449, [3] = -1.05344954667372501984066689879e1,
            [4] = -2.00087205822486249909675718444, [5] = -1.79589318631187989172765950534e1,
            [6] = 2.79488845294199600508499808837e1, [7] = -2.85899827713502369474065508674,
            [8] = -8.87285693353062954433549289258, [9] = 1.23605671757943030647266201528e1,
            [10] = 6.43392746015763530355970484046e-1},
        [13] = {[0] = 5.61675022830479523392909219681e-2, [6] = 2.53500210216624811088794765333e-1,
            [7] = -2.46239037470802489917441475441e-1, [8] = -1.24191423263816360469010140626e-1,
            [9] = 1.5329179827876569731206322685e-1, [10] = 8.20105229563468988491666602057e-3,
            [11] = 7.56789766054569976138603589584e-3, [12] = -8.298e-3},
        [14] = {[0] = 3.18346481635021405060768473261e-2, [5] = 2.83009096723667755288322961402e-2,
            [6] = 5.35419883074385676223797384372e-2, [7] = -5.49237485713909884646569340306e-2,
            [10] = -1.08347328697249322858509316994e-4, [11] = 3.82571090835658412954920192323e-4,
            [12] = -3.40465008687404560802977114492e-4, [13] = 1.41312443674632500278074618366e-1},
        [15] = {[0] = -4.28896301583791923408573538692e-1, [5] = -4.69762141536116384314449447206,
            [6] = 7.68342119606259904184240953878, [7] = 4.06898981839711007970213554331,
            [8] = 3.56727187455281109270669543021e-1, [12] = -1.39902416515901462129418009734e-3,
            [13] = 2.9475147891527723389556272149, [14] = -9.15095847217987001081870187138},
    },
    .b = {[0] = 5.42937341165687622380535766363e-2, [5] = 4.45031289275240888144113950566,
        [6] = 1.89151789931450038304281599044, [7] = -5.8012039600105847814672114227,
        [8] = 3.1116436695781989440891606237e-1, [9] = -1.52160949662516078556178806805e-1,
        [10] = 2.01365400804030348374776537501e-1, [11] = 4.47106157277725905176885569043e-2},
    .e = {[0] = 0.1312004499419488073250102996e-1, [5] = -0.1225156446376204440720569753e+1,
        [6] = -0.4957589496572501915214079952, [7] = 0.1664377182454986536961530415e+1,
        [8] = -0.3503288487499736816886487290, [9] = 0.3341791187130174790297318841,
        [10] = 0.8192320648511571246570742613e-1, [11] = -0.2235530786388629525884427845e-1},
    .e3 = {[0] = 5.42937341165687622380535766363e-2 - 0.244094488188976377952755905512,
        [5] = 4.45031289275240888144113950566, [6] = 1.89151789931450038304281599044,
        [7] = -5.8012039600105847814672114227,
        [8] = 3.1116436695781989440891606237e-1 - 0.733846688281611857341361741547,
        [9] = -1.52160949662516078556178806805e-1, [10] = 2.01365400804030348374776537501e-1,
        [11] = 4.47106157277725905176885569043e-2 - 0.220588235294117647058823529412e-1},
    .d = {
        {[0] = -0.84289382761090128651353491142e+1, [5] = 0.56671495351937776962531783590,
            [6] = -0.30689499459498916912797304727e+1, [7] = 0.23846676565120698287728149680e+1,
            [8] = 0.21170345824450282767155149946e+1, [9] = -0.87139158377797299206789907490,
            [10] = 0.22404374302607882758541771650e+1, [11] = 0.63157877876946881815570249290,
            [12] = -0.88990336451333310820698117400e-1, [13] = 0.18148505520854727256656404962e+2,
            [14] = -0.91946323924783554000451984436e+1, [15] = -0.44360363875948939664310572000e+1},
        {[0] = 0.10427508642579134603413151009e+2, [5] = 0.24228349177525818288430175319e+3,
            [6] = 0.16520045171727028198505394887e+3, [7] = -0.37454675472269020279518312152e+3,
            [8] = -0.22113666853125306036270938578e+2, [9] = 0.77334326684722638389603898808e+1,
            [10] = -0.30674084731089398182061213626e+2, [11] = -0.93321305264302278729567221706e+1,
            [12] = 0.15697238121770843886131091075e+2, [13] = -0.31139403219565177677282850411e+2,
            [14] = -0.93529243588444783865713862664e+1, [15] = 0.35816841486394083752465898540e+2},
        {[0] = 0.19985053242002433820987653617e+2, [5] = -0.38703730874935176555105901742e+3,
            [6] = -0.18917813819516756882830838328e+3, [7] = 0.52780815920542364900561016686e+3,
            [8] = -0.11573902539959630126141871134e+2, [9] = 0.68812326946963000169666922661e+1,
            [10] = -0.10006050966910838403183860980e+1, [11] = 0.77771377980534432092869265740,
            [12] = -0.27782057523535084065932004339e+1, [13] = -0.60196695231264120758267380846e+2,
            [14] = 0.84320405506677161018159903784e+2, [15] = 0.11992291136182789328035130030e+2},
        {[0] = -0.25693933462703749003312586129e+2, [5] = -0.15418974869023643374053993627e+3,
            [6] = -0.23152937917604549567536039109e+3, [7] = 0.35763911791061412378285349910e+3,
            [8] = 0.93405324183624310003907691704e+2, [9] = -0.37458323136451633156875139351e+2,
            [10] = 0.10409964950896230045147246184e+3, [11] = 0.29840293426660503123344363579e+2,
            [12] = -0.43533456590011143754432175058e+2, [13] = 0.96324553959188282948394950600e+2,
            [14] = -0.39177261675615439165231486172e+2, [15] = -0.14972683625798562581422125276e+3},
    },
};

/* The step-size controller, separate from the method. */
typedef struct {
    double safety;     /* 0.9 */
    double min_factor; /* 0.2 */
    double max_factor; /* 10 */
    double beta;       /* PI coefficient; 0 gives SciPy's controller */
} controller;

/* The closed loop as generated by CasADi (its entry point is pendulum_rhs).  Flattened, with pointers
 * known to be non-null, so that the generated null checks fold away and the sine and cosine of the
 * angle become one sincos call.  Not inlined: one copy serves every stage. */
static __attribute__((noinline, flatten, nonnull)) void rhs(const double *x, const double *gains,
                                                            const double *params, double *x_dot) {
    const casadi_real *arg[PENDULUM_SZ_ARG];
    casadi_real *res[PENDULUM_SZ_RES];
    casadi_int iw[PENDULUM_SZ_IW + 1];
    casadi_real w[PENDULUM_SZ_W + 1];
    arg[0] = x;
    arg[1] = gains;
    arg[2] = params;
    res[0] = x_dot;
    pendulum_rhs(arg, res, iw, w, 0);
}

/* The Jacobian of the closed loop (CasADi's pendulum_jac, dense and column-major). */
static __attribute__((noinline, flatten, nonnull)) void jacobian(const double *x, const double *gains,
                                                                 const double *params, double *J) {
    const casadi_real *arg[PENDULUM_SZ_ARG];
    casadi_real *res[PENDULUM_SZ_RES];
    casadi_int iw[PENDULUM_SZ_IW + 1];
    casadi_real w[PENDULUM_SZ_W + 1];
    arg[0] = x;
    arg[1] = gains;
    arg[2] = params;
    res[0] = J;
    pendulum_jac(arg, res, iw, w, 0);
}

/* The inverse of the NX x NX matrix A (destroyed) by LU with partial pivoting; 0 if it is singular or not
 * finite.  (NX = 4: the explicit inverse makes each of the six stage solves one matrix-vector product.) */
static inline int invert(double A[NX][NX], double inverse[NX][NX]) {
    int piv[NX];
    for (int k = 0; k < NX; ++k) {
        int p = k;
        for (int i = k + 1; i < NX; ++i)
            if (fabs(A[i][k]) > fabs(A[p][k])) p = i;
        piv[k] = p;
        if (!(fabs(A[p][k]) > 0.0 && fabs(A[p][k]) < INFINITY)) return 0;
        if (p != k)
            for (int j = 0; j < NX; ++j) {
                const double swap = A[k][j];
                A[k][j] = A[p][j];
                A[p][j] = swap;
            }
        for (int i = k + 1; i < NX; ++i) {
            A[i][k] /= A[k][k];
            for (int j = k + 1; j < NX; ++j) A[i][j] -= A[i][k] * A[k][j];
        }
    }
    for (int c = 0; c < NX; ++c) { /* column c of the inverse: solve L U x = P e_c */
        double x[NX] = {0.0};
        x[c] = 1.0;
        for (int k = 0; k < NX; ++k) /* all the row interchanges first (the rows of L were swapped too) */
            if (piv[k] != k) {
                const double swap = x[k];
                x[k] = x[piv[k]];
                x[piv[k]] = swap;
            }
        for (int k = 0; k < NX; ++k)
            for (int i = k + 1; i < NX; ++i) x[i] -= A[i][k] * x[k];
        for (int k = NX - 1; k >= 0; --k) {
            for (int j = k + 1; j < NX; ++j) x[k] -= A[k][j] * x[j];
            x[k] /= A[k][k];
        }
        for (int i = 0; i < NX; ++i) inverse[i][c] = x[i];
    }
    return 1;
}

static inline int all_finite(const double *v) {
    int ok = 1;
    for (int i = 0; i < NX; ++i) ok &= isfinite(v[i]) != 0;
    return ok;
}

/* The input of stage s: y + h sum_{j < s} a[s][j] K[j] (zero coefficients skipped). */
static inline __attribute__((always_inline)) void stage_input(const tableau *T, int s, const double *y, double h,
                                                              double K[][NX], double *stage) {
    for (int i = 0; i < NX; ++i) {
        double sum = 0.0;
        UNROLL
        for (int j = 0; j < s; ++j)
            if (T->a[s][j] != 0.0) sum += T->a[s][j] * K[j][i];
        stage[i] = y[i] + h * sum;
    }
}

/* The square of the error norm of a step of size h from y to y_new (NaN if non-finite).  The step is
 * accepted when it is below 1; the controller takes its logarithm, so no square root is needed. */
static inline __attribute__((always_inline)) double error_norm2(const tableau *T, const double *y,
                                                                const double *y_new, double h, double K[][NX],
                                                                double rtol, double atol) {
    double norm5 = 0.0, norm3 = 0.0;
    for (int i = 0; i < NX; ++i) {
        const double scale = atol + rtol * MAX(fabs(y[i]), fabs(y_new[i]));
        double err5 = 0.0, err3 = 0.0;
        UNROLL
        for (int j = 0; j <= T->stages; ++j) {
            if (T->e[j] != 0.0) err5 += T->e[j] * K[j][i];
            if (T->two_estimates && T->e3[j] != 0.0) err3 += T->e3[j] * K[j][i];
        }
        err5 /= scale;
        norm5 += err5 * err5;
        if (T->two_estimates) {
            err3 /= scale;
            norm3 += err3 * err3;
        }
    }
    if (!T->two_estimates) return h * h * (norm5 / NX);
    if (norm5 == 0.0 && norm3 == 0.0) return 0.0;
    return h * h * norm5 * (norm5 / ((norm5 + 0.01 * norm3) * NX));
}

/* Extra stage k (0-based) of the dense output of the step from y of size h: K[s + 1 + k]. */
static inline __attribute__((always_inline)) void dense_stage(const tableau *T, int k, const double *gains,
                                                              const double *params, const double *y, double h,
                                                              double K[][NX]) {
    double stage[NX];
    stage_input(T, T->stages + 1 + k, y, h, K, stage);
    rhs(stage, gains, params, K[T->stages + 1 + k]);
}

/* The dense-output terms F of the step from y (K[0]) to y_new (K[s]) of size h, its extra stages done. */
static inline __attribute__((always_inline)) void dense_coefficients(const tableau *T, const double *y,
                                                                     const double *y_new, double h, double K[][NX],
                                                                     double F[][NX]) {
    const int last = T->stages + T->dense_stages;
    for (int i = 0; i < NX; ++i) {
        const double dy = y_new[i] - y[i];
        F[0][i] = dy;
        F[1][i] = h * K[0][i] - dy;
        F[2][i] = 2.0 * dy - h * (K[0][i] + K[T->stages][i]);
        UNROLL
        for (int r = 0; r < T->dense_rows; ++r) {
            double sum = 0.0;
            UNROLL
            for (int j = 0; j <= last; ++j)
                if (T->d[r][j] != 0.0) sum += T->d[r][j] * K[j][i];
            F[3 + r][i] = h * sum;
        }
    }
}

/* The dense-output terms F, evaluating the extra stages first. */
static inline __attribute__((always_inline)) void dense_terms(const tableau *T, const double *gains,
                                                              const double *params, const double *y,
                                                              const double *y_new, double h, double K[][NX],
                                                              double F[][NX]) {
    UNROLL
    for (int k = 0; k < T->dense_stages; ++k) dense_stage(T, k, gains, params, y, h, K);
    dense_coefficients(T, y, y_new, h, K, F);
}

/* y(t + theta h) from the dense-output terms (Hairer's form, or a polynomial in theta: see monomial_dense). */
static inline __attribute__((always_inline)) void dense_eval(const tableau *T, double F[][NX], const double *y,
                                                             double theta, double *out) {
    const double weight[2] = {theta, T->monomial_dense ? theta : 1.0 - theta};
    for (int i = 0; i < NX; ++i) {
        double acc = 0.0;
        UNROLL
        for (int k = 3 + T->dense_rows - 1; k >= 0; --k) acc = (F[k][i] + acc) * weight[k & 1];
        out[i] = y[i] + acc;
    }
}

static inline double rms_scaled(const double *v, const double *scale) {
    double sum = 0.0;
    for (int i = 0; i < NX; ++i) sum += (v[i] / scale[i]) * (v[i] / scale[i]);
    return sqrt(sum / NX);
}

/* SciPy's select_initial_step (one more evaluation of f). */
static double initial_step(const tableau *T, const double *gains, const double *params, const double *y,
                           const double *f0, double interval, double rtol, double atol) {
    double scale[NX], y1[NX], f1[NX], df[NX];
    for (int i = 0; i < NX; ++i) scale[i] = atol + fabs(y[i]) * rtol;
    const double d0 = rms_scaled(y, scale), d1 = rms_scaled(f0, scale);
    double h0 = (d0 < 1e-5 || d1 < 1e-5) ? 1e-6 : 0.01 * d0 / d1;
    h0 = MIN(h0, interval);
    for (int i = 0; i < NX; ++i) y1[i] = y[i] + h0 * f0[i];
    rhs(y1, gains, params, f1);
    for (int i = 0; i < NX; ++i) df[i] = f1[i] - f0[i];
    const double d2 = rms_scaled(df, scale) / h0;
    double h1;
    if (d1 <= 1e-15 && d2 <= 1e-15)
        h1 = MAX(1e-6, h0 * 1e-3);
    else
        h1 = pow(0.01 / MAX(d1, d2), 1.0 / (T->error_order + 1));
    const double h = MIN(MIN(100 * h0, h1), interval);
    return h > 0.0 && h < INFINITY ? h : h0; /* NaN from a non-finite trial: start at h0, let control act */
}

/* The factor of the next step: safety err^(-alpha) err_old^beta within [min_factor, max_factor] after an
 * accepted step (at most 1 right after a rejection; max_factor for err = 0), and safety err^(-alpha), at
 * least min_factor, after a rejected one (min_factor for a non-finite err).  log_err is log(err),
 * log_err_old log(max(err_old, 1e-4)) of the last accepted step. */
static inline double step_factor(const controller *ctl, double alpha, int accepted, double log_err,
                                 double log_err_old, int after_rejection) {
    if (!accepted) {
        if (!(log_err < INFINITY)) return ctl->min_factor;
        const double proposed = ctl->safety * exp(-alpha * log_err);
        return MAX(ctl->min_factor, proposed);
    }
    double factor = ctl->max_factor;
    if (log_err > -INFINITY) {
        const double proposed = ctl->safety * exp(-alpha * log_err + ctl->beta * log_err_old);
        factor = MIN(ctl->max_factor, MAX(ctl->min_factor, proposed));
    }
    return after_rejection ? MIN(1.0, factor) : factor;
}

/* What all runs of a call share. */
typedef struct {
    const double *t_out; /* output times, increasing, after t0; the last is the end time */
    int64_t n_out;
    double t0, t_end, rtol, atol, runaway, x_max;
    int64_t max_steps;
    controller ctl;
    double alpha;
} problem;

/* One run in progress. */
typedef struct {
    const double *gains, *params;
    double x_ref;
    double *out;   /* (n_out, NX) */
    double *trace; /* (trace_capacity, 1 + NX) or NULL */
    int64_t trace_capacity;
    double t, h, t_new, step, log_err_old;
    int64_t accepted, rejected, evaluations, jacobians, next;
    int after_rejection, trial_nonfinite, status;
    double y[NX], y_new[NX];
    double K[MAX_STAGES][NX];
    /* AUTO's BDF stretches (see "BDF" below): the backward differences D[j] = nabla^j y at the step R->h,
     * the order, the accepted steps since h or the order last changed, the Jacobian J (column-major, as CasADi
     * writes it; have_jacobian: J was evaluated at some state of this stretch, jacobian_current: at the
     * present step) and the inverse of I - c J (iteration_valid: for the present h and order). */
    double D[BDF_MAX_ORDER + 3][NX];
    double J[NX * NX];
    double iteration[NX][NX];
    int order, equal_steps, have_jacobian, jacobian_current, iteration_valid;
    double h_explicit; /* the step DOP853 took last before the stretch */
} run_state;

/* x(t + theta h) alone, by the dense output (the same arithmetic as dense_eval's for that component). */
static inline __attribute__((always_inline)) double dense_x(const tableau *T, double F[][NX], const double *y,
                                                            double theta) {
    const double weight[2] = {theta, T->monomial_dense ? theta : 1.0 - theta};
    double acc = 0.0;
    UNROLL
    for (int k = 3 + T->dense_rows - 1; k >= 0; --k) acc = (F[k][PENDULUM_IX] + acc) * weight[k & 1];
    return y[PENDULUM_IX] + acc;
}

/* Whether the accepted step of run R may take the cart off the track: |x_new| > x_max, or the cubic Hermite
 * bound max(|x|, |x_new|) + 4/27 h (|xdot| + |xdot_new|) of x over the step, times 3, reaches x_max. */
static inline int may_leave(const tableau *T, const problem *P, const run_state *R) {
    const double x = fabs(R->y[PENDULUM_IX]), x_new = fabs(R->y_new[PENDULUM_IX]);
    const double speeds = fabs(R->K[0][PENDULUM_IX]) + fabs(R->K[T->stages][PENDULUM_IX]);
    return x_new > P->x_max || MAX(x, x_new) + (3.0 * 4.0 / 27.0) * R->step * speeds >= P->x_max;
}

/* The first crossing of the track's edge in the accepted step of run R (dense-output terms F): theta in (0, 1]
 * of the event, or 0 if no sampled point of the step is off the track.  See the header for what is found. */
static __attribute__((noinline)) double crossing(const tableau *T, const problem *P, const run_state *R,
                                                 double F[][NX]) {
    enum { SAMPLES = 8 };
    double lo = 0.0, x_lo = R->y[PENDULUM_IX], hi = 0.0, x_hi = 0.0;
    int k = 1;
    for (; k <= SAMPLES; ++k) {
        hi = (double)k / SAMPLES;
        x_hi = k < SAMPLES ? dense_x(T, F, R->y, hi) : R->y_new[PENDULUM_IX];
        if (!(fabs(x_hi) <= P->x_max)) break; /* off the track (or NaN, which ends the run anyway) */
        lo = hi;
        x_lo = x_hi;
    }
    if (k > SAMPLES) return 0.0;
    const double side = x_hi < 0.0 ? -1.0 : 1.0;
    double g_lo = side * x_lo - P->x_max, g_hi = side * x_hi - P->x_max; /* g_lo <= 0 < g_hi */
    double w_lo = g_lo, w_hi = g_hi; /* the Illinois method's weighted values */
    int kept = 0;                    /* the end kept by the last iteration: -1 lo, +1 hi */
    for (int iteration = 0; iteration < 200 && hi - lo > 0x1p-50; ++iteration) {
        double c = hi - w_hi * (hi - lo) / (w_hi - w_lo);
        if (!(c > lo && c < hi)) c = 0.5 * (lo + hi);
        const double g = side * dense_x(T, F, R->y, c) - P->x_max;
        if (g == 0.0) return c;
        if (g < 0.0) {
            lo = c, g_lo = w_lo = g;
            if (kept == 1) w_hi *= 0.5;
            kept = 1;
        } else { /* beyond the edge, or NaN */
            hi = c, g_hi = w_hi = g;
            if (kept == -1) w_lo *= 0.5;
            kept = -1;
        }
    }
    return -g_lo < g_hi ? (lo > 0.0 ? lo : hi) : hi; /* the end nearer the edge (never theta = 0) */
}

/* Start run R at y0: K[0] and the first step.  Returns 1 if the run is already over. */
static inline int start(const tableau *T, const problem *P, run_state *R, const double *y0) {
    R->t = P->t0;
    R->accepted = R->rejected = R->next = R->jacobians = 0;
    R->have_jacobian = 0;
    R->evaluations = 1;
    R->after_rejection = R->trial_nonfinite = 0;
    R->log_err_old = LOG_MIN_ERR_OLD;
    R->status = STATUS_OK;
    R->h = 0.0;
    for (int i = 0; i < NX; ++i) R->y[i] = y0[i];
    rhs(R->y, R->gains, R->params, R->K[0]);
    if (!all_finite(R->y) || !all_finite(R->K[0])) {
        R->status = STATUS_NONFINITE;
        return 1;
    }
    if (fabs(R->y[PENDULUM_IX]) > P->x_max) {
        R->status = STATUS_OFF_TRACK;
        return 1;
    }
    R->h = initial_step(T, R->gains, R->params, R->y, R->K[0], P->t_end - P->t0, P->rtol, P->atol);
    ++R->evaluations;
    return 0;
}

/* Whether run R must stop before its next attempt (its status says why). */
static inline int must_stop(const problem *P, run_state *R) {
    if (R->accepted + R->rejected >= P->max_steps) {
        R->status = STATUS_MAX_STEPS;
        return 1;
    }
    /* SciPy's smallest step, 10 units in the last place of t (computed only when h comes near it) */
    if (!(R->h >= 2.3e-15 * fabs(R->t) + 1e-300) && R->h < 10.0 * (nextafter(R->t, INFINITY) - R->t)) {
        R->status = R->trial_nonfinite ? STATUS_NONFINITE : STATUS_STEP_TOO_SMALL;
        return 1;
    }
    return 0;
}

/* One step attempt of each of the n runs R[0..n-1], stage by stage across the runs: y_new, K[1..s] and
 * the squared error norm err2[l]. */
static inline __attribute__((always_inline)) void attempt(const tableau *T, const problem *P, run_state **R, int n,
                                                          double *err2) {
    double stage[PENDULUM_MAX_LANES][NX];
    for (int l = 0; l < n; ++l) {
        double t_new = R[l]->t + R[l]->h;
        if (t_new > P->t_end) t_new = P->t_end;
        R[l]->t_new = t_new;
        R[l]->step = t_new - R[l]->t;
    }
    UNROLL
    for (int s = 1; s < T->stages; ++s) {
        for (int l = 0; l < n; ++l) stage_input(T, s, R[l]->y, R[l]->step, R[l]->K, stage[l]);
        for (int l = 0; l < n; ++l) rhs(stage[l], R[l]->gains, R[l]->params, R[l]->K[s]);
    }
    for (int l = 0; l < n; ++l) {
        run_state *r = R[l];
        for (int i = 0; i < NX; ++i) {
            double sum = 0.0;
            UNROLL
            for (int j = 0; j < T->stages; ++j)
                if (T->b[j] != 0.0) sum += T->b[j] * r->K[j][i];
            r->y_new[i] = r->y[i] + r->step * sum;
        }
    }
    for (int l = 0; l < n; ++l) rhs(R[l]->y_new, R[l]->gains, R[l]->params, R[l]->K[T->stages]);
    for (int l = 0; l < n; ++l)
        err2[l] = error_norm2(T, R[l]->y, R[l]->y_new, R[l]->step, R[l]->K, P->rtol, P->atol);
}

/* Accept or reject the attempt of run R (squared error norm err2): the next step size, the outputs the
 * step covers (by dense output; one that falls on t_new takes y_new), and the checks of the new state.
 * Returns 1 if the run is over (its status says how). */
static inline __attribute__((always_inline)) int conclude(const tableau *T, const problem *P, run_state *R,
                                                          double err2, const controller *ctl, double alpha,
                                                          double (*given)[NX]) {
    const double log_err = 0.5 * log(err2);
    R->evaluations += T->stages;
    if (!(err2 < 1.0)) { /* rejected, also when the error is NaN */
        ++R->rejected;
        R->trial_nonfinite = !(err2 < INFINITY);
        R->h = R->step * step_factor(ctl, alpha, 0, log_err, R->log_err_old, R->after_rejection);
        R->after_rejection = 1;
        return 0;
    }
    ++R->accepted;
    R->trial_nonfinite = 0;
    R->h = R->step * step_factor(ctl, alpha, 1, log_err, R->log_err_old, R->after_rejection);
    R->log_err_old = MAX(log_err, LOG_MIN_ERR_OLD);
    R->after_rejection = 0;
    const double *t_out = P->t_out;
    double own[MAX_DENSE_TERMS][NX];
    double (*F)[NX] = given != NULL ? given : own; /* BDF steps (and the switch to BDF) bring theirs */
    int have_dense = given != NULL;
    double theta_event = 0.0; /* > 0: the cart leaves the track at t + theta_event step */
    if (P->x_max < INFINITY && may_leave(T, P, R) && all_finite(R->y_new) && all_finite(R->K[T->stages])) {
        if (!have_dense) {
            dense_terms(T, R->gains, R->params, R->y, R->y_new, R->step, R->K, F);
            R->evaluations += T->dense_stages;
            have_dense = 1;
        }
        theta_event = crossing(T, P, R, F);
    }
    if (theta_event > 0.0) { /* outputs up to the event, the event state, and the end of the run */
        const double t_event = theta_event < 1.0 ? R->t + theta_event * R->step : R->t_new;
        double y_event[NX];
        if (theta_event < 1.0)
            dense_eval(T, F, R->y, theta_event, y_event);
        else
            for (int i = 0; i < NX; ++i) y_event[i] = R->y_new[i];
        for (; R->next < P->n_out && t_out[R->next] < t_event; ++R->next)
            dense_eval(T, F, R->y, (t_out[R->next] - R->t) / R->step, R->out + R->next * NX);
        if (R->next < P->n_out && t_out[R->next] == t_event) {
            for (int i = 0; i < NX; ++i) R->out[R->next * NX + i] = y_event[i];
            ++R->next;
        }
        R->t = t_event;
        for (int i = 0; i < NX; ++i) R->y[i] = y_event[i];
        if (R->trace != NULL && R->accepted <= R->trace_capacity) {
            double *row = R->trace + (R->accepted - 1) * (NX + 1);
            row[0] = R->t;
            for (int i = 0; i < NX; ++i) row[1 + i] = R->y[i];
        }
        R->status = STATUS_OFF_TRACK;
        return 1;
    }
    if (R->next < P->n_out && t_out[R->next] < R->t_new) { /* outputs inside the step: dense output */
        if (!have_dense) {
            dense_terms(T, R->gains, R->params, R->y, R->y_new, R->step, R->K, F);
            R->evaluations += T->dense_stages;
        }
        for (; R->next < P->n_out && t_out[R->next] < R->t_new; ++R->next)
            dense_eval(T, F, R->y, (t_out[R->next] - R->t) / R->step, R->out + R->next * NX);
    }
    if (R->next < P->n_out && t_out[R->next] == R->t_new) { /* an output at the end of the step */
        for (int i = 0; i < NX; ++i) R->out[R->next * NX + i] = R->y_new[i];
        ++R->next;
    }
    R->t = R->t_new;
    for (int i = 0; i < NX; ++i) {
        R->y[i] = R->y_new[i];
        R->K[0][i] = R->K[T->stages][i];
    }
    if (R->trace != NULL && R->accepted <= R->trace_capacity) {
        double *row = R->trace + (R->accepted - 1) * (NX + 1);
        row[0] = R->t;
        for (int i = 0; i < NX; ++i) row[1 + i] = R->y[i];
    }
    if (!all_finite(R->y) || !all_finite(R->K[0])) {
        R->status = STATUS_NONFINITE;
        return 1;
    }
    if (fabs(R->y[PENDULUM_IX] - R->x_ref) > P->runaway || fabs(R->y[PENDULUM_IXDOT]) > P->runaway) {
        R->status = STATUS_RUNAWAY;
        return 1;
    }
    return R->t >= P->t_end;
}

/* Where the results of a call go, and where its runs come from. */
typedef struct {
    int64_t n_runs;
    const double *x0, *gains, *params, *x_ref;
    int64_t x0_stride, gains_stride, params_stride, x_ref_stride;
    double *out, *t_reached, *final, *trace;
    int *status;
    int64_t *stats;
    int64_t trace_capacity;
} batch;

static inline void finish(const problem *P, const batch *B, int64_t run, const run_state *R) {
    for (int64_t j = R->next; j < P->n_out; ++j)
        for (int i = 0; i < NX; ++i) R->out[j * NX + i] = NAN;
    B->status[run] = R->status;
    B->stats[4 * run] = R->accepted;
    B->stats[4 * run + 1] = R->rejected;
    B->stats[4 * run + 2] = R->evaluations;
    B->stats[4 * run + 3] = R->jacobians;
    B->t_reached[run] = R->t;
    for (int i = 0; i < NX; ++i) B->final[run * NX + i] = R->y[i];
}

/* The first run of the next chunk of runs from the shared counter (n_runs or more: none left). */
static inline int64_t claim_chunk(int64_t *counter, int64_t chunk) {
    int64_t first;
#ifdef _OPENMP
#pragma omp atomic capture
#endif
    {
        first = *counter;
        *counter += chunk;
    }
    return first;
}

/* Point run state R at the inputs and outputs of run r. */
static inline void bind_run(const problem *P, const batch *B, int64_t r, run_state *R) {
    R->gains = B->gains + r * B->gains_stride;
    R->params = B->params + r * B->params_stride;
    R->x_ref = B->x_ref[r * B->x_ref_stride];
    R->out = B->out + r * P->n_out * NX;
    R->trace = B->n_runs == 1 ? B->trace : NULL;
    R->trace_capacity = B->trace_capacity;
}

/* The runs this thread takes, chunk by chunk from the shared counter, `lanes` of them in lockstep. */
static inline __attribute__((always_inline)) void integrate_runs(const tableau *T, const problem *P, const batch *B,
                                                                 int lanes, int64_t *counter, int64_t chunk) {
    run_state slots[PENDULUM_MAX_LANES];
    run_state *active[PENDULUM_MAX_LANES];
    int64_t run_of[PENDULUM_MAX_LANES]; /* by slot */
    int free_slots[PENDULUM_MAX_LANES], n_free = lanes, n = 0;
    double err2[PENDULUM_MAX_LANES];
    int64_t next = 0, stop = 0;
    for (int k = 0; k < lanes; ++k) free_slots[k] = lanes - 1 - k;
    for (;;) {
        while (n_free > 0) { /* fill the idle lanes */
            if (next == stop) {
                const int64_t first = claim_chunk(counter, chunk);
                if (first >= B->n_runs) break;
                next = first;
                stop = MIN(first + chunk, B->n_runs);
            }
            const int64_t r = next++;
            const int slot = free_slots[--n_free];
            run_state *R = &slots[slot];
            bind_run(P, B, r, R);
            if (start(T, P, R, B->x0 + r * B->x0_stride)) {
                finish(P, B, r, R);
                free_slots[n_free++] = slot;
                continue;
            }
            run_of[slot] = r;
            active[n++] = R;
        }
        if (n == 0) break;
        for (int l = 0; l < n; ++l) {
            if (must_stop(P, active[l])) {
                const int slot = (int)(active[l] - slots);
                finish(P, B, run_of[slot], active[l]);
                free_slots[n_free++] = slot;
                active[l--] = active[--n];
            }
        }
        if (n == 0) continue;
        attempt(T, P, active, n, err2);
        for (int l = 0, m = n; l < m; ++l) {
            if (conclude(T, P, active[l], err2[l], &P->ctl, P->alpha, NULL)) {
                const int slot = (int)(active[l] - slots);
                finish(P, B, run_of[slot], active[l]);
                free_slots[n_free++] = slot;
                active[l] = NULL;
            }
        }
        int kept = 0; /* compact the lanes that go on */
        for (int l = 0; l < n; ++l)
            if (active[l] != NULL) active[kept++] = active[l];
        n = kept;
    }
}

/* One specialisation of the loop per tableau, so that the compiler folds its coefficients. */
static void runs_dopri5(const problem *P, const batch *B, int lanes, int64_t *counter, int64_t chunk) {
    integrate_runs(&DOPRI5, P, B, lanes, counter, chunk);
}

static void runs_dop853(const problem *P, const batch *B, int lanes, int64_t *counter, int64_t chunk) {
    integrate_runs(&DOP853, P, B, lanes, counter, chunk);
}

/* ---- BDF, for the stiff stretches of method AUTO ----
 * SciPy's BDF (scipy/integrate/_ivp/bdf.py; Shampine & Reichelt, "The MATLAB ODE suite", SIAM J. Sci. Comput.
 * 18, 1997): the numerical differentiation formulas of orders 1 to 5 (BDF with ode15s's kappa), with variable
 * order and quasi-constant step size.  The past is held as the backward differences D[j] = nabla^j y_n at the
 * step h; a change of step or order re-samples them (change_D).  Each step solves its implicit equation by a
 * simplified Newton iteration with the matrix I - c J (c = h / alpha_k) inverted once and kept while h and the
 * order stay; J is the exact Jacobian CasADi emits, evaluated again only when the iteration does not converge.
 * The constants, the Newton test, the error estimate, the order selection and the step control are SciPy's.
 * Two differences: a stretch starts at order 5 from the history of the last DOP853 step (its dense output at
 * seven points h apart, h a sixth of that step) instead of order 1, and the dense output on an accepted step is
 * the interpolating polynomial of the step's own order through its grid (as in SciPy), in powers of theta. */
#define BDF_NEWTON_MAXITER 4
#define BDF_MIN_FACTOR 0.2
#define BDF_MAX_FACTOR 10.0

/* kappa of ode15s; gamma_k = sum_{i <= k} 1/i; alpha_k = (1 - kappa_k) gamma_k; the error constant of order k is
 * kappa_k gamma_k + 1 / (k + 1). */
static const double BDF_KAPPA[BDF_MAX_ORDER + 1] = {0.0, -0.1850, -1.0 / 9.0, -0.0823, -0.0415, 0.0};
static const double BDF_GAMMA[BDF_MAX_ORDER + 1] = {0.0, 1.0, 1.5, 11.0 / 6.0, 25.0 / 12.0, 137.0 / 60.0};

/* BDF controls the local error of the solution it carries on, where DOP853 controls the error of a lower-order
 * companion and carries on the higher-order solution: at one tolerance a BDF stretch ends up ten to
 * twenty times less accurate than a DOP853 stretch (the final states of the batch benchmark's subset, settled
 * runs: median error 9.5e-7 against 7.8e-8 at rtol = atol = 1e-7).  So that "auto" means one accuracy in both
 * of its phases, BDF runs at BDF_TOLERANCE times the tolerances (rtol not below SciPy's floor of 100 machine
 * epsilons). */
#define BDF_TOLERANCE 0.05

static inline double bdf_rtol(double rtol) { return MAX(BDF_TOLERANCE * rtol, 100.0 * DBL_EPSILON); }

static inline double bdf_alpha(int k) { return (1.0 - BDF_KAPPA[k]) * BDF_GAMMA[k]; }

static inline double bdf_error_constant(int k) { return BDF_KAPPA[k] * BDF_GAMMA[k] + 1.0 / (k + 1); }

/* What the shared stepping code (conclude, crossing, dense_eval) needs to know of a BDF step: K[1] is f at the
 * last Newton iterate (within the Newton tolerance of y_new), and the dense output has up to five terms in
 * powers of theta. */
static const tableau BDF_STEP = {.stages = 1, .dense_rows = 2, .error_order = BDF_MAX_ORDER, .monomial_dense = 1};

/* SciPy's compute_R(k, 1), the same for every order k (its leading (k + 1) x (k + 1) block): the signed binomial
 * coefficients U[i][j] = (-1)^i C(j, i), which are their own inverse. */
static const double BDF_BINOMIAL[BDF_MAX_ORDER + 1][BDF_MAX_ORDER + 1] = {
    {1, 1, 1, 1, 1, 1},  {0, -1, -2, -3, -4, -5}, {0, 0, 1, 3, 6, 10},
    {0, 0, 0, -1, -4, -10}, {0, 0, 0, 0, 1, 5},   {0, 0, 0, 0, 0, -1},
};

/* SciPy's compute_R(order, factor): the (order + 1) x (order + 1) matrix that, with BDF_BINOMIAL, re-samples
 * backward differences at a step `factor` times the present one: R[i][j] = prod_{r = 1..i} (r - 1 - factor j) / r. */
static void bdf_resampling(int order, double factor, double R[BDF_MAX_ORDER + 1][BDF_MAX_ORDER + 1]) {
    static const double reciprocal[BDF_MAX_ORDER + 1] = {0.0, 1.0, 1.0 / 2, 1.0 / 3, 1.0 / 4, 1.0 / 5};
    for (int j = 0; j <= order; ++j) R[0][j] = 1.0;
    for (int i = 1; i <= order; ++i)
        for (int j = 0; j <= order; ++j) R[i][j] = R[i - 1][j] * (i - 1 - factor * j) * reciprocal[i];
}

/* SciPy's change_D: the differences of run R at the step `factor` times the present one (its order kept);
 * equal steps start again from zero, and the Newton matrix is out of date. */
static void bdf_change_step(run_state *R, double factor) {
    const int k = R->order;
    double Rm[BDF_MAX_ORDER + 1][BDF_MAX_ORDER + 1], RU[BDF_MAX_ORDER + 1][BDF_MAX_ORDER + 1];
    double D[BDF_MAX_ORDER + 1][NX];
    bdf_resampling(k, factor, Rm);
    for (int i = 0; i <= k; ++i)
        for (int j = 0; j <= k; ++j) {
            double sum = 0.0;
            for (int m = 0; m <= j; ++m) sum += Rm[i][m] * BDF_BINOMIAL[m][j]; /* (BDF_BINOMIAL is upper triangular) */
            RU[i][j] = sum;
        }
    for (int j = 0; j <= k; ++j)
        for (int i = 0; i < NX; ++i) {
            double sum = 0.0;
            for (int m = 0; m <= k; ++m) sum += RU[m][j] * R->D[m][i];
            D[j][i] = sum;
        }
    for (int j = 0; j <= k; ++j)
        for (int i = 0; i < NX; ++i) R->D[j][i] = D[j][i];
    R->h *= factor;
    R->equal_steps = 0;
    R->iteration_valid = 0;
}

/* Start a BDF stretch of run R at the end of its DOP853 step from y_old (dense-output terms F, step size
 * `step`): order 5, h = step / 6, and D[0..6] the backward differences of the dense output at t - j h. */
static void bdf_start(run_state *R, const double *y_old, double F[][NX], double step) {
    double v[BDF_MAX_ORDER + 2][NX];
    const int points = BDF_MAX_ORDER + 2;
    for (int i = 0; i < NX; ++i) v[0][i] = R->y[i];
    for (int j = 1; j < points; ++j) dense_eval(&DOP853, F, y_old, 1.0 - (double)j / (points - 1), v[j]);
    for (int k = 1; k < points; ++k) /* v[j] becomes nabla^k y at t - (j - k) h for j >= k */
        for (int j = points - 1; j >= k; --j)
            for (int i = 0; i < NX; ++i) v[j][i] = v[j - 1][i] - v[j][i];
    for (int j = 0; j < points; ++j)
        for (int i = 0; i < NX; ++i) R->D[j][i] = v[j][i];
    for (int i = 0; i < NX; ++i) R->D[BDF_MAX_ORDER + 2][i] = 0.0;
    R->order = BDF_MAX_ORDER;
    R->h = step / (points - 1);
    R->h_explicit = step;
    R->equal_steps = 0;
    R->have_jacobian = R->jacobian_current = R->iteration_valid = 0;
}

/* SciPy's solve_bdf_system: the simplified Newton iteration for y = y_predict + d of the step of run R, from
 * c, psi and the error scale.  Returns 1 if it converged (y, d, and in f_last f at the last iterate before
 * the final correction); *iterations counts the evaluations of f. */
static int bdf_newton(const problem *P, run_state *R, const double *y_predict, double c, const double *psi,
                      const double *scale, double *y, double *d, double *f_last, int *iterations) {
    const double rtol = bdf_rtol(P->rtol);
    const double tolerance = MAX(10.0 * DBL_EPSILON / rtol, MIN(0.03, sqrt(rtol)));
    double dy_norm_old = -1.0;
    for (int i = 0; i < NX; ++i) y[i] = y_predict[i], d[i] = 0.0;
    for (int k = 0; k < BDF_NEWTON_MAXITER; ++k) {
        double residual[NX], dy[NX];
        rhs(y, R->gains, R->params, f_last);
        *iterations = k + 1;
        if (!all_finite(f_last)) {
            R->trial_nonfinite = 1;
            return 0;
        }
        for (int i = 0; i < NX; ++i) residual[i] = c * f_last[i] - psi[i] - d[i];
        for (int i = 0; i < NX; ++i) {
            double sum = 0.0;
            for (int j = 0; j < NX; ++j) sum += R->iteration[i][j] * residual[j];
            dy[i] = sum;
        }
        const double dy_norm = rms_scaled(dy, scale);
        const double rate = dy_norm_old >= 0.0 ? dy_norm / dy_norm_old : -1.0;
        double rate_power = 1.0; /* rate^(BDF_NEWTON_MAXITER - k), by multiplication (pow costs more) */
        for (int m = k; m < BDF_NEWTON_MAXITER; ++m) rate_power *= rate;
        if (rate >= 0.0 && (rate >= 1.0 || rate_power / (1.0 - rate) * dy_norm > tolerance)) return 0;
        if (!(dy_norm < INFINITY)) return 0;
        for (int i = 0; i < NX; ++i) y[i] += dy[i], d[i] += dy[i];
        if (dy_norm == 0.0 || (rate >= 0.0 && rate / (1.0 - rate) * dy_norm < tolerance)) return 1;
        dy_norm_old = dy_norm;
    }
    return 0;
}

/* The dense-output terms of the accepted BDF step of run R (its differences updated, its order k and step h
 * not yet changed): the interpolating polynomial y(t_new + s h) = sum_j D[j] prod_{i < j} (s + i) / (i + 1)
 * of SciPy's BdfDenseOutput, with s = theta - 1, in powers of theta: F[m - 1] holds the coefficient of
 * theta^m (the constant term is y, the state at theta = 0).  BDF_BASIS[j][m] is the coefficient of theta^m in
 * prod_{i < j} (theta - 1 + i) / (i + 1). */
static const double BDF_BASIS[BDF_MAX_ORDER + 1][BDF_MAX_ORDER + 1] = {
    {1, 0, 0, 0, 0, 0},
    {-1, 1, 0, 0, 0, 0},
    {0, -1.0 / 2, 1.0 / 2, 0, 0, 0},
    {0, -1.0 / 6, 0, 1.0 / 6, 0, 0},
    {0, -1.0 / 12, -1.0 / 24, 1.0 / 12, 1.0 / 24, 0},
    {0, -1.0 / 20, -1.0 / 24, 1.0 / 24, 1.0 / 24, 1.0 / 120},
};

static void bdf_dense_terms(const run_state *R, double F[][NX]) {
    for (int m = 1; m <= BDF_MAX_ORDER; ++m)
        for (int i = 0; i < NX; ++i) {
            double sum = 0.0;
            for (int j = m; j <= R->order; ++j) sum += BDF_BASIS[j][m] * R->D[j][i];
            F[m - 1][i] = sum;
        }
}

/* One BDF attempt of run R at its step R->h (the last to t_end).  Accepted: returns 1 with y_new, K[1], the
 * dense terms F, and R->h, R->order and D made ready for the next step.
 * Rejected: returns 0 with R->h (and D) reduced. */
static int bdf_attempt(const problem *P, run_state *R, double F[][NX]) {
    if (R->t + R->h >= P->t_end) { /* the last step ends at t_end */
        if (R->t + R->h != P->t_end) bdf_change_step(R, (P->t_end - R->t) / R->h);
        R->t_new = P->t_end;
    } else {
        R->t_new = R->t + R->h;
    }
    R->step = R->t_new - R->t;
    const int k = R->order;
    const double rtol = bdf_rtol(P->rtol), atol = BDF_TOLERANCE * P->atol;
    double y_predict[NX], psi[NX], scale[NX], y[NX], d[NX];
    for (int i = 0; i < NX; ++i) {
        double sum = 0.0, weighted = 0.0;
        for (int j = 0; j <= k; ++j) sum += R->D[j][i];
        for (int j = 1; j <= k; ++j) weighted += BDF_GAMMA[j] * R->D[j][i];
        y_predict[i] = sum;
        psi[i] = weighted / bdf_alpha(k);
        scale[i] = atol + rtol * fabs(sum);
    }
    const double c = R->h / bdf_alpha(k);
    int iterations = 0, converged = 0;
    for (;;) {
        if (!R->have_jacobian) {
            jacobian(y_predict, R->gains, R->params, R->J);
            ++R->jacobians;
            R->have_jacobian = R->jacobian_current = 1;
            R->iteration_valid = 0;
        }
        if (!R->iteration_valid) {
            double W[NX][NX];
            for (int i = 0; i < NX; ++i)
                for (int j = 0; j < NX; ++j) W[i][j] = (i == j ? 1.0 : 0.0) - c * R->J[j * NX + i];
            R->iteration_valid = invert(W, R->iteration);
        }
        int used = 0;
        converged = R->iteration_valid && bdf_newton(P, R, y_predict, c, psi, scale, y, d, R->K[1], &used);
        iterations += used;
        if (converged || R->jacobian_current) break;
        R->have_jacobian = 0; /* a fresh Jacobian at y_predict, and try again */
    }
    R->evaluations += iterations;
    if (!converged) {
        bdf_change_step(R, 0.5);
        return 0;
    }
    const double safety = 0.9 * (2 * BDF_NEWTON_MAXITER + 1) / (2 * BDF_NEWTON_MAXITER + iterations);
    double norm = 0.0;
    for (int i = 0; i < NX; ++i) {
        scale[i] = atol + rtol * fabs(y[i]);
        const double scaled = bdf_error_constant(k) * d[i] / scale[i];
        norm += scaled * scaled;
    }
    norm /= NX;
    if (!(norm <= 1.0)) { /* rejected, also when the error is NaN (the Newton matrix is kept, as in SciPy) */
        const double factor = norm < INFINITY ? MAX(BDF_MIN_FACTOR, safety * pow(norm, -0.5 / (k + 1))) : 0.5;
        const int valid = R->iteration_valid;
        bdf_change_step(R, factor);
        R->iteration_valid = valid;
        return 0;
    }
    for (int i = 0; i < NX; ++i) { /* the differences of the new step (SciPy: "this elegant code") */
        R->y_new[i] = y[i];
        R->D[k + 2][i] = d[i] - R->D[k + 1][i];
        R->D[k + 1][i] = d[i];
        for (int j = k; j >= 0; --j) R->D[j][i] += R->D[j + 1][i];
    }
    bdf_dense_terms(R, F);
    R->jacobian_current = 0;
    if (++R->equal_steps < k + 1) return 1;
    /* the order of the next step: the one whose error estimate allows the largest step */
    double norm_down = INFINITY, norm_up = INFINITY;
    if (k > 1) norm_down = 0.0;
    if (k < BDF_MAX_ORDER) norm_up = 0.0;
    for (int i = 0; i < NX; ++i) {
        if (k > 1) norm_down += pow(bdf_error_constant(k - 1) * R->D[k][i] / scale[i], 2);
        if (k < BDF_MAX_ORDER) norm_up += pow(bdf_error_constant(k + 1) * R->D[k + 2][i] / scale[i], 2);
    }
    const double factors[3] = {pow(norm_down / NX, -0.5 / k), pow(norm, -0.5 / (k + 1)),
                               pow(norm_up / NX, -0.5 / (k + 2))};
    int best = 0;
    for (int m = 1; m < 3; ++m)
        if (factors[m] > factors[best]) best = m;
    R->order = k + best - 1;
    bdf_change_step(R, MIN(BDF_MAX_FACTOR, safety * factors[best]));
    return 1;
}

/* ---- AUTO: DOP853, switching to BDF where the problem is stiff (the idea of LSODA) ----
 * DOP853 watches its own steps as dop853.f does: after an accepted step, h |lambda| is estimated by
 * h ||f(y_new) - f(y_12)|| / ||y_new - y_12|| (y_12 the input of the 12th stage, which sits at t + h).  When it
 * stays above STIFF_BOUND for STIFF_STEPS accepted steps, the run goes on with BDF (above).  The bound is a
 * quarter of DOP853's stability interval (6.1), not near it: a BDF step costs about two evaluations against
 * DOP853's 12 to 15, so BDF pays off well before DOP853's step is limited by stability, wherever a fast mode
 * has decayed and stays decayed; the 30 steps keep the switch out of a swing-up, where h |lambda| passes 1.5
 * in short bursts and BDF would take many short steps.  (Measured on case 1 over rtol = atol = 1e-6 ... 1e-10:
 * bounds of 2 and 3 with 15 steps needed up to 12 % more evaluations; 1.5 with 15 steps switched inside the
 * swing-up at 1e-6 and 1e-8 and was slower there.)  BDF goes back to
 * DOP853 when h ||J||_inf (an upper bound of h |lambda|, J the Jacobian of the stretch) stays below
 * NONSTIFF_BOUND for NONSTIFF_STEPS accepted steps that are at least as long as DOP853's last step before the
 * stretch (BDF starts with short steps), and a fresh Jacobian confirms it: DOP853 is then stable at that step,
 * and needs no Jacobian.  Both keep the dense output on the output times, the track and runaway
 * checks; BDF has its own step control (SciPy's).  Runs are integrated one per thread (no lanes). */
#define STIFF_BOUND 1.5
#define STIFF_STEPS 30
#define NONSTIFF_BOUND 1.5
#define NONSTIFF_STEPS 6

/* h |lambda| of DOP853's accepted step of run R, estimated as dop853.f does (0 if not measurable). */
static inline double stiffness_estimate(const tableau *T, run_state *R) {
    double stage[NX], num = 0.0, den = 0.0;
    stage_input(T, T->stages - 1, R->y, R->step, R->K, stage);
    for (int i = 0; i < NX; ++i) {
        const double df = R->K[T->stages][i] - R->K[T->stages - 1][i], dy = R->y_new[i] - stage[i];
        num += df * df;
        den += dy * dy;
    }
    return den > 0.0 ? R->step * sqrt(num / den) : 0.0;
}

/* ||J||_inf of a column-major NX x NX matrix. */
static inline double norm_inf(const double *J) {
    double largest = 0.0;
    for (int i = 0; i < NX; ++i) {
        double row = 0.0;
        for (int j = 0; j < NX; ++j) row += fabs(J[j * NX + i]);
        largest = MAX(largest, row);
    }
    return largest;
}

/* Run R from its start to its end under AUTO.  Returns when the run is over (its status says how). */
static void integrate_auto(const problem *P, run_state *R) {
    int stiff = 0, count = 0; /* count: consecutive accepted steps that call for the other method */
    while (!must_stop(P, R)) {
        if (!stiff) {
            double err2, F[MAX_DENSE_TERMS][NX], y_old[NX];
            run_state *lane[1] = {R};
            attempt(&DOP853, P, lane, 1, &err2);
            const int accepted = err2 < 1.0;
            const double h_lambda = accepted ? stiffness_estimate(&DOP853, R) : 0.0;
            if (accepted) count = h_lambda > STIFF_BOUND ? count + 1 : 0;
            const int switching = count >= STIFF_STEPS;
            if (switching) { /* the step's dense output starts the BDF history */
                dense_terms(&DOP853, R->gains, R->params, R->y, R->y_new, R->step, R->K, F);
                R->evaluations += DOP853.dense_stages;
                for (int i = 0; i < NX; ++i) y_old[i] = R->y[i];
            }
            const double step = R->step;
            if (conclude(&DOP853, P, R, err2, &P->ctl, P->alpha, switching ? F : NULL)) return;
            if (switching) {
                stiff = 1, count = 0;
                bdf_start(R, y_old, F, step);
            }
        } else {
            double F[MAX_DENSE_TERMS][NX];
            if (!bdf_attempt(P, R, F)) {
                ++R->rejected;
                continue;
            }
            R->trial_nonfinite = 0;
            const double h_next = R->h, h_rho = R->step * norm_inf(R->J);
            R->evaluations -= BDF_STEP.stages; /* conclude counts a stage that bdf_attempt counted already */
            /* BDF has its own step control: conclude sees an accepted step of error 0 (no log and exp) */
            if (conclude(&BDF_STEP, P, R, 0.0, &P->ctl, P->alpha, F)) return;
            R->h = h_next;
            count = h_rho < NONSTIFF_BOUND && R->step >= R->h_explicit ? count + 1 : 0;
            if (count >= NONSTIFF_STEPS) {
                jacobian(R->y, R->gains, R->params, R->J);
                ++R->jacobians;
                R->have_jacobian = R->jacobian_current = 1;
                R->iteration_valid = 0;
                count = 0;
                if (R->step * norm_inf(R->J) < NONSTIFF_BOUND) { /* confirmed: DOP853 from f(y) on */
                    stiff = 0;
                    rhs(R->y, R->gains, R->params, R->K[0]);
                    ++R->evaluations;
                    R->log_err_old = LOG_MIN_ERR_OLD;
                    R->after_rejection = 0;
                }
            }
        }
    }
}

/* The runs this thread takes under AUTO, chunk by chunk from the shared counter, one at a time. */
static void runs_auto(const problem *P, const batch *B, int64_t *counter, int64_t chunk) {
    run_state R;
    for (;;) {
        const int64_t first = claim_chunk(counter, chunk);
        if (first >= B->n_runs) return;
        for (int64_t r = first; r < MIN(first + chunk, B->n_runs); ++r) {
            bind_run(P, B, r, &R);
            if (!start(&DOP853, P, &R, B->x0 + r * B->x0_stride)) integrate_auto(P, &R);
            finish(P, B, r, &R);
        }
    }
}

/* 1 if compiled with OpenMP, else 0 (then runs are integrated one after the other). */
EXPORT int pendulum_adaptive_openmp(void) {
#ifdef _OPENMP
    return 1;
#else
    return 0;
#endif
}

/* The default PI coefficient beta of a method (-1 for an unknown method). */
EXPORT double pendulum_adaptive_beta(int method) {
    return method == METHOD_DOPRI5 ? DOPRI5.beta : method == METHOD_DOP853 || method == METHOD_AUTO ? DOP853.beta : -1.0;
}

/* Integrate n_runs runs from t0 through the output times t_out[0..n_out-1].  Row r of x0, gains, params
 * and x_ref is at r times its stride (0: one row shared by all runs); x_max is the track's half-length
 * (INFINITY: no track).  Writes out (n_runs, n_out, NX), status (n_runs), stats (n_runs, 4: accepted steps,
 * rejected steps, evaluations of f), t_reached (n_runs) and final (n_runs, NX: the state at t_reached); trace (trace_capacity, 1 + NX) or NULL receives (t, y) after each accepted step of a single
 * run.  Returns 0, -1 for an unknown method, -2 for a bad argument. */
EXPORT int pendulum_adaptive_run(int method, int64_t n_runs, const double *x0, int64_t x0_stride, const double *gains,
                                 int64_t gains_stride, const double *params, int64_t params_stride,
                                 const double *x_ref, int64_t x_ref_stride, double runaway, double x_max, double t0,
                                 const double *t_out, int64_t n_out, double rtol, double atol, int64_t max_steps,
                                 double safety, double min_factor, double max_factor, double beta, int threads,
                                 int lanes, int64_t chunk, double *out, int *status, int64_t *stats,
                                 double *t_reached, double *final, double *trace, int64_t trace_capacity) {
    if (method != METHOD_DOPRI5 && method != METHOD_DOP853 && method != METHOD_AUTO) return -1;
    if (n_runs < 0 || n_out < 1 || lanes < 1 || lanes > PENDULUM_MAX_LANES || chunk < 1) return -2;
    if (!(x_max > 0.0)) return -2;
    const tableau *T = method == METHOD_DOPRI5 ? &DOPRI5 : &DOP853;
    const problem P = {t_out, n_out, t0, t_out[n_out - 1], rtol, atol, runaway, x_max, max_steps,
                       {safety, min_factor, max_factor, beta}, 1.0 / (T->error_order + 1) - T->beta_weight * beta};
    const batch B = {n_runs, x0, gains, params, x_ref, x0_stride, gains_stride, params_stride, x_ref_stride,
                     out, t_reached, final, trace, status, stats, trace_capacity};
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
        else
            runs_auto(&P, &B, &counter, chunk);
    }
    return 0;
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

/* One step of size h from y, for tests: y_new, the error norm, and the dense output at
 * theta[0..n_theta-1] into dense (n_theta, NX). */
static inline __attribute__((always_inline)) void one_step(const tableau *T, const double *y, const double *gains,
                                                           const double *params, double h, double rtol,
                                                           double atol, const double *theta, int64_t n_theta,
                                                           double *y_new, double *err, double *dense) {
    const problem P = {&h, 1, 0.0, h, rtol, atol, INFINITY, INFINITY, 1, {0.9, 0.2, 10.0, 0.0}, 0.0};
    run_state R = {.gains = gains, .params = params, .t = 0.0, .h = h};
    run_state *lanes[1] = {&R};
    double err2, F[MAX_DENSE_TERMS][NX];
    for (int i = 0; i < NX; ++i) R.y[i] = y[i];
    rhs(R.y, gains, params, R.K[0]);
    attempt(T, &P, lanes, 1, &err2);
    *err = sqrt(err2);
    for (int i = 0; i < NX; ++i) y_new[i] = R.y_new[i];
    dense_terms(T, gains, params, R.y, R.y_new, R.step, R.K, F);
    for (int64_t k = 0; k < n_theta; ++k) dense_eval(T, F, R.y, theta[k], dense + k * NX);
}

/* The entry point of one_step.  Returns 0, or -1 for an unknown method. */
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
