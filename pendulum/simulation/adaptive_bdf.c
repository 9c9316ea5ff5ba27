/* adaptive_bdf.c - SciPy's variable-order BDF: method BDF, and the stiff stretches of method AUTO
 * (adaptive_auto.c).
 *
 * SciPy's BDF (scipy/integrate/_ivp/bdf.py; Shampine & Reichelt, "The MATLAB ODE suite", SIAM J. Sci. Comput.
 * 18, 1997): the numerical differentiation formulas of orders 1 to 5 (BDF with ode15s's kappa), with variable
 * order and quasi-constant step size.  The past is held as the backward differences D[j] = nabla^j y_n at the
 * step h; a change of step or order re-samples them (bdf_change_step, SciPy's change_D).  Each step solves its
 * implicit equation by a simplified Newton iteration with the matrix I - c J (c = h / alpha_k) inverted once
 * and kept while h and the order stay; J is the exact Jacobian CasADi emits, evaluated again (at the predicted
 * state) only when the iteration does not converge with the one it has.  The constants, the Newton test, the
 * error estimate, the order selection and the step control are SciPy's, at the tolerances of problem.bdf
 * (adaptive_run.c).  Method BDF starts as SciPy does (bdf_begin): order 1, SciPy's first step for an error of
 * order 1, J at the initial state; AUTO starts a stretch from DOP853's history instead (adaptive_auto.c).
 *
 * The dense output of an accepted step is SciPy's BdfDenseOutput, the interpolating polynomial through the
 * step's grid of the step's order, or of the next step's where the order changes after the step (SciPy forms
 * it then), here in powers of theta (adaptive_dense.c).  An accepted step goes on through accept_step
 * (adaptive_events.c) like any other; it needs no evaluation of f for its dense output, so every step is
 * searched for a crossing of the track's edge.  The NaN of a non-finite f ends the Newton iteration (a
 * rejected attempt, flagged non-finite), as the error norm of a non-finite state rejects a step.
 */
#define BDF_NEWTON_MAXITER 4
#define BDF_MIN_FACTOR 0.2
#define BDF_MAX_FACTOR 10.0

/* kappa of ode15s; gamma_k = sum_{i <= k} 1/i; alpha_k = (1 - kappa_k) gamma_k; the error constant of order k is
 * kappa_k gamma_k + 1 / (k + 1). */
static const double BDF_KAPPA[BDF_MAX_ORDER + 1] = {0.0, -0.1850, -1.0 / 9.0, -0.0823, -0.0415, 0.0};
static const double BDF_GAMMA[BDF_MAX_ORDER + 1] = {0.0, 1.0, 1.5, 11.0 / 6.0, 25.0 / 12.0, 137.0 / 60.0};

static inline double bdf_alpha(int k) { return (1.0 - BDF_KAPPA[k]) * BDF_GAMMA[k]; }

static inline double bdf_error_constant(int k) { return BDF_KAPPA[k] * BDF_GAMMA[k] + 1.0 / (k + 1); }

/* SciPy's tolerances of BDF at rtol and atol (its Newton tolerance included). */
static inline bdf_tolerances bdf_tolerances_of(double rtol, double atol) {
    const bdf_tolerances tolerances = {rtol, atol, MAX(10.0 * DBL_EPSILON / rtol, MIN(0.03, sqrt(rtol)))};
    return tolerances;
}

/* The inverse of the NX x NX matrix A (destroyed) by LU with partial pivoting; 0 if it is singular or not
 * finite.  (NX = 4: the explicit inverse makes each Newton iteration one matrix-vector product.) */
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
    bdf_memory *M = &R->bdf;
    const int k = M->order;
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
            for (int m = 0; m <= k; ++m) sum += RU[m][j] * M->D[m][i];
            D[j][i] = sum;
        }
    for (int j = 0; j <= k; ++j)
        for (int i = 0; i < NX; ++i) M->D[j][i] = D[j][i];
    R->h *= factor;
    M->equal_steps = 0;
    M->iteration_valid = 0;
}

/* SciPy's solve_bdf_system: the simplified Newton iteration for y = y_predict + d of the step of run R, from
 * c, psi and the error scale.  Returns 1 if it converged (y, d, and in f_last f at the last iterate before
 * the final correction); *iterations counts the evaluations of f. */
static int bdf_newton(const problem *P, run_state *R, const double *y_predict, double c, const double *psi,
                      const double *scale, double *y, double *d, double *f_last, int *iterations) {
    const double tolerance = P->bdf.newton;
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
            for (int j = 0; j < NX; ++j) sum += R->bdf.iteration[i][j] * residual[j];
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

/* The dense output of the accepted BDF step of run R, as SciPy's BdfDenseOutput gives it: its differences
 * updated and, where the order changes after the step, the order of the next step set, but its step h (the one
 * just taken) not yet changed; the interpolating polynomial y(t_new + s h) = sum_{j <= order} D[j]
 * prod_{i < j} (s + i) / (i + 1), with s = theta - 1, in powers of theta: F[m - 1] holds the coefficient of
 * theta^m (the constant term is y, the state at theta = 0).  (SciPy forms it after re-sampling the differences
 * at the next step, which leaves that polynomial as it is.)  BDF_BASIS[j][m] is the coefficient of theta^m in
 * prod_{i < j} (theta - 1 + i) / (i + 1). */
static const double BDF_BASIS[BDF_MAX_ORDER + 1][BDF_MAX_ORDER + 1] = {
    {1, 0, 0, 0, 0, 0},
    {-1, 1, 0, 0, 0, 0},
    {0, -1.0 / 2, 1.0 / 2, 0, 0, 0},
    {0, -1.0 / 6, 0, 1.0 / 6, 0, 0},
    {0, -1.0 / 12, -1.0 / 24, 1.0 / 12, 1.0 / 24, 0},
    {0, -1.0 / 20, -1.0 / 24, 1.0 / 24, 1.0 / 24, 1.0 / 120},
};

static void bdf_dense(const run_state *R, dense_output *out) {
    out->terms = BDF_MAX_ORDER;
    out->hairer = 0;
    for (int m = 1; m <= BDF_MAX_ORDER; ++m)
        for (int i = 0; i < NX; ++i) {
            double sum = 0.0;
            for (int j = m; j <= R->bdf.order; ++j) sum += BDF_BASIS[j][m] * R->bdf.D[j][i];
            out->F[m - 1][i] = sum;
        }
}

/* One BDF attempt of run R at its step R->h (the last to t_end).  Accepted: returns the order of the step
 * (1 to 5), with y_new, K[1], its dense output D (bdf_dense), and R->h, the order and the differences made
 * ready for the next step.  Rejected: returns 0, with R->h (and the differences) reduced. */
static int bdf_attempt(const problem *P, run_state *R, dense_output *D) {
    bdf_memory *M = &R->bdf;
    if (R->t + R->h >= P->t_end) { /* the last step ends at t_end */
        if (R->t + R->h != P->t_end) bdf_change_step(R, (P->t_end - R->t) / R->h);
        R->t_new = P->t_end;
    } else {
        R->t_new = R->t + R->h;
    }
    R->step = R->t_new - R->t;
    R->h = R->step; /* as SciPy: the step is t_new - t, rounded */
    const int k = M->order;
    const double rtol = P->bdf.rtol, atol = P->bdf.atol;
    double y_predict[NX], psi[NX], scale[NX], y[NX], d[NX];
    for (int i = 0; i < NX; ++i) {
        double sum = 0.0, weighted = 0.0;
        for (int j = 0; j <= k; ++j) sum += M->D[j][i];
        for (int j = 1; j <= k; ++j) weighted += BDF_GAMMA[j] * M->D[j][i];
        y_predict[i] = sum;
        psi[i] = weighted / bdf_alpha(k);
        scale[i] = atol + rtol * fabs(sum);
    }
    const double c = R->h / bdf_alpha(k);
    int iterations = 0, used = 0, converged = 0; /* evaluations of f in all solves, and in the last one */
    for (;;) {
        if (!M->have_jacobian) {
            jacobian(y_predict, R->gains, R->params, M->J);
            ++R->jacobians;
            M->have_jacobian = M->jacobian_current = 1;
            M->iteration_valid = 0;
        }
        if (!M->iteration_valid) {
            double W[NX][NX];
            for (int i = 0; i < NX; ++i)
                for (int j = 0; j < NX; ++j) W[i][j] = (i == j ? 1.0 : 0.0) - c * M->J[j * NX + i];
            M->iteration_valid = invert(W, M->iteration);
        }
        used = 0;
        converged = M->iteration_valid && bdf_newton(P, R, y_predict, c, psi, scale, y, d, R->K[1], &used);
        iterations += used;
        if (converged || M->jacobian_current) break;
        M->have_jacobian = 0; /* a fresh Jacobian at y_predict, and try again */
    }
    R->evaluations += iterations;
    if (!converged) {
        bdf_change_step(R, 0.5);
        return 0;
    }
    /* SciPy's safety factor, from the iterations of the solve that converged */
    const double safety = 0.9 * (2 * BDF_NEWTON_MAXITER + 1) / (2 * BDF_NEWTON_MAXITER + used);
    double norm = 0.0;
    for (int i = 0; i < NX; ++i) {
        scale[i] = atol + rtol * fabs(y[i]);
        const double scaled = bdf_error_constant(k) * d[i] / scale[i];
        norm += scaled * scaled;
    }
    norm /= NX;
    if (!(norm <= 1.0)) { /* rejected, also when the error is NaN (the Newton matrix is kept, as in SciPy) */
        const double factor = norm < INFINITY ? MAX(BDF_MIN_FACTOR, safety * pow(norm, -0.5 / (k + 1))) : 0.5;
        const int valid = M->iteration_valid;
        bdf_change_step(R, factor);
        M->iteration_valid = valid;
        return 0;
    }
    for (int i = 0; i < NX; ++i) { /* the differences of the new step (SciPy: "this elegant code") */
        R->y_new[i] = y[i];
        M->D[k + 2][i] = d[i] - M->D[k + 1][i];
        M->D[k + 1][i] = d[i];
        for (int j = k; j >= 0; --j) M->D[j][i] += M->D[j + 1][i];
    }
    M->jacobian_current = 0;
    if (++M->equal_steps < k + 1) {
        bdf_dense(R, D);
        return k;
    }
    /* the order of the next step: the one whose error estimate allows the largest step */
    double norm_down = INFINITY, norm_up = INFINITY;
    if (k > 1) norm_down = 0.0;
    if (k < BDF_MAX_ORDER) norm_up = 0.0;
    for (int i = 0; i < NX; ++i) {
        if (k > 1) norm_down += pow(bdf_error_constant(k - 1) * M->D[k][i] / scale[i], 2);
        if (k < BDF_MAX_ORDER) norm_up += pow(bdf_error_constant(k + 1) * M->D[k + 2][i] / scale[i], 2);
    }
    const double factors[3] = {pow(norm_down / NX, -0.5 / k), pow(norm, -0.5 / (k + 1)),
                               pow(norm_up / NX, -0.5 / (k + 2))};
    int best = 0;
    for (int m = 1; m < 3; ++m)
        if (factors[m] > factors[best]) best = m;
    M->order = k + best - 1;
    bdf_dense(R, D); /* (of the order of the next step, as SciPy's) */
    bdf_change_step(R, MIN(BDF_MAX_FACTOR, safety * factors[best]));
    return k;
}

/* The end of an accepted BDF step of order `order` of run R (dense output D).  Returns 1 if the run is over. */
static inline int bdf_accept(const problem *P, run_state *R, const dense_output *D, int order) {
    ++R->accepted;
    R->trial_nonfinite = 0;
    return accept_step(P, R, D, P->x_max < INFINITY && all_finite(R->y_new), order, NULL);
}

/* Start method BDF on run R (started: y, f(y) in K[0] and the first step R->h) as SciPy's BDF starts: order 1,
 * D[0] = y, D[1] = h f(y), and the Jacobian at y (not counted as current for the first step, as in SciPy). */
static void bdf_begin(run_state *R) {
    bdf_memory *M = &R->bdf;
    for (int j = 0; j < BDF_MAX_ORDER + 3; ++j)
        for (int i = 0; i < NX; ++i) M->D[j][i] = 0.0;
    for (int i = 0; i < NX; ++i) {
        M->D[0][i] = R->y[i];
        M->D[1][i] = R->K[0][i] * R->h;
    }
    M->order = 1;
    M->equal_steps = 0;
    jacobian(R->y, R->gains, R->params, M->J);
    ++R->jacobians;
    M->have_jacobian = 1;
    M->jacobian_current = M->iteration_valid = 0;
}

/* Run R (started) from its start to its end under method BDF (its status says how it ended). */
static void integrate_bdf(const problem *P, run_state *R) {
    bdf_begin(R);
    while (!must_stop(P, R)) {
        dense_output D;
        const int order = bdf_attempt(P, R, &D);
        if (order == 0)
            ++R->rejected;
        else if (bdf_accept(P, R, &D, order))
            return;
    }
}
