/* The Newmark-Newton loop in C (docs/MODEL.md section 5), compiled by vbi.solve.backends: the
   same algorithm, step for step, as the NumPy reference loop of vbi.solve.newmark (the tests
   compare the two to 1e-12). vbi.solve.backends prepends what this file uses from its one
   table: BETA, GAMMA, SINGULAR_RES and `struct run` (every array and number of a run).
   Arrays are C-contiguous doubles, matrices row-major.

   The unknowns are X = (q_1..q_n, vehicle DOFs). The vehicles' DOFs fall into diagonal
   blocks (one per vehicle, blocks[b] .. blocks[b + 1] - 1) coupled only to the beam's n
   modes, so a step's linear system is block-arrow shaped: solve() eliminates the blocks
   first (pivoting inside each), then the beam's n x n Schur complement; entries outside the
   pattern are zero and never touched. With tyres (r->coupled) each step's matrices are
   assembled here from the tyre map (assemble()), and a unilateral tyre's active set is
   decided here too (tyre_flags()); without, they are given (r->J, C, K, F). Return codes:
   -1 success, else the failing step k with *res the relative residual, or SINGULAR_RES for a
   singular linear system. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

static void swap(double *a, double *b) { const double t = *a; *a = *b; *b = t; }

/* x = A^-1 b for the block-arrow A (N x N; blocks of rows and columns nb[0] = n <= ... <=
   nb[nblocks] = N, each coupled to rows and columns 0..n-1 only); A is overwritten.
   Gaussian elimination with partial pivoting inside each block, then inside the beam's
   Schur complement. Returns 0 for an exactly singular pivot block. */
static int solve(int N, int n, int nblocks, const int *nb, double *A, const double *b, double *x)
{
    for (int i = 0; i < N; i++) x[i] = b[i];
    for (int blk = 0; blk <= nblocks; blk++) { /* the vehicle blocks, then the beam's n x n */
        const int veh = blk < nblocks; /* a vehicle's: rows and columns 0..beam-1 take part too */
        const int lo = veh ? nb[blk] : 0, hi = veh ? nb[blk + 1] : n, beam = veh ? n : 0;
        for (int c = lo; c < hi; c++) {
            int p = c; /* the pivot: the largest |A_rc| of the block's rows r >= c */
            double big = fabs(A[c * N + c]);
            for (int r = c + 1; r < hi; r++)
                if (fabs(A[r * N + c]) > big) { big = fabs(A[r * N + c]); p = r; }
            if (big == 0.0) return 0;
            if (p != c) {
                for (int k = c; k < hi; k++) swap(A + c * N + k, A + p * N + k);
                for (int k = 0; k < beam; k++) swap(A + c * N + k, A + p * N + k);
                swap(x + c, x + p);
            }
            const double inv = 1.0 / A[c * N + c];
            for (int pass = 0; pass < 2; pass++) /* rows below c in its block, then the beam's */
                for (int r = pass ? 0 : c + 1, e = pass ? beam : hi; r < e; r++) {
                    double f = A[r * N + c] * inv;
                    if (f == 0.0) continue;
                    for (int k = c + 1; k < hi; k++) A[r * N + k] -= f * A[c * N + k];
                    for (int k = 0; k < beam; k++) A[r * N + k] -= f * A[c * N + k];
                    x[r] -= f * x[c];
                }
        }
    }
    for (int blk = nblocks; blk >= 0; blk--) { /* back: the beam's block first, then each */
        const int veh = blk < nblocks;
        const int lo = veh ? nb[blk] : 0, hi = veh ? nb[blk + 1] : n, beam = veh ? n : 0;
        for (int c = hi - 1; c >= lo; c--) {
            double s = x[c];
            for (int k = c + 1; k < hi; k++) s -= A[c * N + k] * x[k];
            for (int k = 0; k < beam; k++) s -= A[c * N + k] * x[k];
            x[c] = s / A[c * N + c];
        }
    }
    return 1;
}

/* N_i = sum (K3_ijkl q_k q_l + C3_ijkl q_k qd_l) q_j and, unless dq is NULL, its Jacobians
   (two loop nests: the force alone is a third less work) */
static void cubic(int n, const double *K3, const double *C3, const double *q,
                  const double *qd, double *Nq, double *dq, double *dqd)
{
    const int n2 = n * n, n3 = n * n * n;
    for (int i = 0; i < n; i++) {
        Nq[i] = 0.0;
        for (int j = 0; j < n; j++) {
            double t2 = 0.0, u2 = 0.0, d = 0.0;
            if (dq) {
                for (int k = 0; k < n; k++)
                    for (int m = 0; m < n; m++) {
                        t2 += K3[i * n3 + j * n2 + k * n + m] * q[k] * q[m];
                        u2 += C3[i * n3 + j * n2 + k * n + m] * q[k] * qd[m];
                        d += C3[i * n3 + k * n2 + m * n + j] * q[k] * q[m];
                    }
                dq[i * n + j] = 3.0 * t2 + 2.0 * u2;
                dqd[i * n + j] = d;
            } else {
                for (int k = 0; k < n; k++)
                    for (int m = 0; m < n; m++) {
                        t2 += K3[i * n3 + j * n2 + k * n + m] * q[k] * q[m];
                        u2 += C3[i * n3 + j * n2 + k * n + m] * q[k] * qd[m];
                    }
            }
            Nq[i] += (t2 + u2) * q[j];
        }
    }
}

/* The block-arrow pattern of row i: columns 0..n-1 and lo[i]..hi[i]-1 (the beam's rows:
   every column; a vehicle's rows: its own block). NULL lo: every row is full. */
static void matvec(int N, int n, const int *lo, const int *hi, const double *A,
                   const double *x, double *out)
{
    for (int i = 0; i < N; i++) {
        double s = 0.0;
        const int a = lo ? lo[i] : n, b = lo ? hi[i] : N;
        for (int j = 0; j < n; j++) s += A[i * N + j] * x[j];
        for (int j = a; j < b; j++) s += A[i * N + j] * x[j];
        out[i] = s;
    }
}

/* out = A on the pattern (entries outside it are zero in both; one vehicle: every entry) */
static void copy_pattern(int N, int n, const int *lo, const int *hi, const double *A, double *out)
{
    if (lo[N - 1] == n) { memcpy(out, A, sizeof(double) * N * N); return; }
    for (size_t i = 0; i < (size_t)N; i++) {
        memcpy(out + i * N, A + i * N, sizeof(double) * n);
        memcpy(out + i * N + lo[i], A + i * N + lo[i], sizeof(double) * (hi[i] - lo[i]));
    }
}

/* One Newmark step from k - 1 to k (vbi.solve.newmark._step) with the matrices J, C, K, F;
   returns the Newton iterations, -1 when Newton did not converge (*res the residual), -2 when
   a linear system was singular. ws: 8 N + n + 2 n^2 + N^2 doubles. */
static int step(const struct run *r, const int *lo, const int *hi, const double *J,
                const double *C, const double *K, const double *F, int k, double *ws, double *res)
{
    const int N = r->N, n = r->n;
    const double dt = r->h[k], *x = r->X + (size_t)(k - 1) * N;
    const double *v = r->Xd + (size_t)(k - 1) * N, *a = r->Xdd + (size_t)(k - 1) * N;
    double *Xn = r->X + (size_t)k * N, *Vn = r->Xd + (size_t)k * N, *An = r->Xdd + (size_t)k * N;
    double *xp = ws, *vp = ws + N, *r0 = ws + 2 * N, *el = ws + 3 * N, *A = ws + 4 * N;
    double *R = ws + 5 * N, *JA = ws + 6 * N, *dA = ws + 7 * N, *Nq = ws + 8 * N;
    double *dq = Nq + n, *dqd = dq + n * n, *Jt = dqd + n * n;
    const double bdt2 = BETA * dt * dt, gdt = GAMMA * dt;
    for (int i = 0; i < N; i++) {
        xp[i] = x[i] + dt * v[i] + (0.5 - BETA) * dt * dt * a[i];
        vp[i] = v[i] + (1.0 - GAMMA) * dt * a[i];
    }
    matvec(N, n, lo, hi, C, vp, el);
    matvec(N, n, lo, hi, K, xp, r0);
    double s0 = 0.0;
    for (int i = 0; i < N; i++) {
        el[i] += r0[i]; /* C vp + K xp */
        r0[i] = el[i] - F[i];
        s0 = fmax(s0, fmax(fabs(F[i]), fabs(el[i])));
    }
    *res = r->nonlinear ? INFINITY : 0.0; /* until a Newton iteration measures it */
    if (!r->nonlinear) { /* a linear step: one solve, J A = -r0, is exact */
        for (int i = 0; i < N; i++) R[i] = -r0[i];
        copy_pattern(N, n, lo, hi, J, Jt);
        if (!solve(N, n, r->nblocks, r->blocks, Jt, R, A)) return -2;
        for (int i = 0; i < N; i++) { Xn[i] = xp[i] + bdt2 * A[i]; Vn[i] = vp[i] + gdt * A[i]; }
        memcpy(An, A, sizeof(double) * N);
        return 1;
    }
    memcpy(A, a, sizeof(double) * N);
    for (int it = 0; it <= r->max_iter; it++) {
        for (int i = 0; i < N; i++) { Xn[i] = xp[i] + bdt2 * A[i]; Vn[i] = vp[i] + gdt * A[i]; }
        /* the tangents at it = 0 (a step always iterates), else once the residual asks */
        cubic(n, r->K3, r->C3, Xn, Vn, Nq, it ? NULL : dq, dqd);
        matvec(N, n, lo, hi, J, A, JA);
        double big = fmax(s0, 1e-300), worst = 0.0;
        for (int i = 0; i < N; i++) {
            R[i] = JA[i] + r0[i];
            if (i < n) R[i] += Nq[i];
            big = fmax(big, fabs(JA[i]));
            worst = fmax(worst, fabs(R[i]));
        }
        *res = worst / big;
        if (*res <= r->tol && it > 0) { memcpy(An, A, sizeof(double) * N); return it; }
        if (it == r->max_iter) break;
        if (it) cubic(n, r->K3, r->C3, Xn, Vn, Nq, dq, dqd);
        copy_pattern(N, n, lo, hi, J, Jt);
        for (int i = 0; i < n; i++) /* the cubic force's tangents on the beam's block */
            for (int j = 0; j < n; j++)
                Jt[i * N + j] += bdt2 * dq[i * n + j] + gdt * dqd[i * n + j];
        if (!solve(N, n, r->nblocks, r->blocks, Jt, R, dA)) return -2;
        for (int i = 0; i < N; i++) A[i] -= dA[i];
    }
    return -1;
}

/* The coupled matrices of row c of the tyre inputs (step k) with the tyres' factors s
   (1 in contact, 0 in the air), as vbi.solve.coupling.assemble does for many steps, added to
   the matrices without tyres r->Cb, Kb, Fb (M = r->Mb has no tyre terms):
     beam   C += sum_a s c_a P_a P_a',  K += sum_a s k_a P_a P_a' + s c_a U_a P_a D_a'
     cross  C_bv = -sum s c_a P_a B_a,  K_bv = -sum s k_a P_a B_a,  C_vb = C_bv'
            K_vb = -sum_a (s k_a B_a' P_a' + s c_a U_a B_a' D_a')
     vehicle C_vv = Cv + sum s c_a B_a' B_a,  K_vv = Kv + sum s k_a B_a' B_a
     loads  F_b = -sum_a p_a P_a,  F_v = f_g + sum_a p_a B_a',  p_a = s (k_a r_a + c_a V_a r'_a)
   and J = M + GAMMA h C + BETA h^2 K. B is given row by row as its nonzeros. */
static void assemble(const struct run *r, const int *lo, const int *hi, int c, const double *s,
                     double hk, double *C, double *K, double *F, double *J)
{
    const int N = r->N, n = r->n;
    const double *M = r->Mb;
    copy_pattern(N, n, lo, hi, r->Cb, C);
    copy_pattern(N, n, lo, hi, r->Kb, K);
    memcpy(F, r->Fb, sizeof(double) * N);
    for (int a = 0; a < r->tyres; a++) {
        const size_t at = (size_t)c * r->tyres + a;
        const double *P = r->P + at * n, *D = r->D + at * n;
        const double sk = s[a] * r->kt[a], sc = s[a] * r->ct[a], U = r->U[at];
        const double push = sk * r->R[at] + r->V[at] * sc * r->S[at];
        for (int i = 0; i < n; i++) {
            if (P[i] == 0.0 && D[i] == 0.0) continue; /* off the beam */
            for (int j = 0; j < n; j++) {
                C[i * N + j] += sc * P[i] * P[j];
                K[i * N + j] += sk * P[i] * P[j] + U * sc * P[i] * D[j];
            }
            F[i] -= push * P[i];
        }
        for (int e = r->Bptr[a]; e < r->Bptr[a + 1]; e++) {
            const int col = n + r->Bcol[e]; const double b = r->Bval[e]; /* B_a's entry at col */
            for (int i = 0; i < n; i++) {
                C[i * N + col] -= sc * P[i] * b;
                K[i * N + col] -= sk * P[i] * b;
                C[col * N + i] -= sc * P[i] * b;
                K[col * N + i] -= (sk * P[i] + U * sc * D[i]) * b;
            }
            for (int f = r->Bptr[a]; f < r->Bptr[a + 1]; f++) {
                const int col2 = n + r->Bcol[f];
                C[col * N + col2] += sc * b * r->Bval[f];
                K[col * N + col2] += sk * b * r->Bval[f];
            }
            F[col] += push * b;
        }
    }
    const double gh = GAMMA * hk, bh2 = BETA * hk * hk; /* J = M + gh C + bh2 K */
    for (int i = 0; i < N; i++) /* on the pattern: columns 0..n-1 and lo[i]..hi[i]-1 */
        for (int part = 0; part < 2; part++)
            for (int j = part ? lo[i] : 0, e = part ? hi[i] : n; j < e; j++)
                J[i * N + j] = M[i * N + j] + gh * C[i * N + j] + bh2 * K[i * N + j];
}

/* The active set at step k (row c of the tyre inputs), as vbi.solve.coupling.contact_flags: a
   tyre carries its force while it is compressed (delta = w + r - B q_v > 0) and the
   spring-damper force k delta + c delta' pushes. */
static void tyre_flags(const struct run *r, int c, const double *x, const double *xd, double *out)
{
    const int n = r->n;
    for (int a = 0; a < r->tyres; a++) {
        const size_t at = (size_t)c * r->tyres + a;
        const double *P = r->P + at * n, *D = r->D + at * n;
        double delta = r->R[at], rate = r->V[at] * r->S[at];
        for (int i = 0; i < n; i++) {
            delta += P[i] * x[i];
            rate += P[i] * xd[i] + r->U[at] * D[i] * x[i];
        }
        for (int e = r->Bptr[a]; e < r->Bptr[a + 1]; e++) {
            delta -= r->Bval[e] * x[n + r->Bcol[e]];
            rate -= r->Bval[e] * xd[n + r->Bcol[e]];
        }
        out[a] = (r->kt[a] * delta + r->ct[a] * rate > 0.0 && delta > 0.0) ? 1.0 : 0.0;
    }
}

/* Steps r->start .. r->start + r->count - 1, in place. */
int run(const struct run *r, double *res)
{
    const int N = r->N, n = r->n, A = r->tyres;
    const size_t NN = (size_t)N * N, nn = (size_t)n * n;
    /* C, K, J, F, the tyres' factors s and nw, the sets tried, then step()'s workspace;
       zeroed: the matrices are written on the block-arrow pattern only */
    double *buf = calloc(4 * NN + 9 * (size_t)N + n + 2 * nn + 12 * (size_t)A + 4, sizeof(double));
    int *lo = malloc(sizeof(int) * 2 * (size_t)N), *hi = lo ? lo + N : NULL, failed = -1;
    if (buf == NULL || lo == NULL) { free(buf); free(lo); *res = SINGULAR_RES; return r->start; }
    for (int i = 0; i < N; i++) { lo[i] = n; hi[i] = N; } /* the beam's rows: full */
    for (int b = 0; b < r->nblocks; b++) /* a vehicle's rows: its own block */
        for (int i = r->blocks[b]; i < r->blocks[b + 1]; i++)
            { lo[i] = r->blocks[b]; hi[i] = r->blocks[b + 1]; }
    double *C = buf, *K = C + NN, *J = K + NN, *F = J + NN;
    double *s = F + N, *nw = s + A + 1, *tried = nw + A + 1, *ws = tried + 8 * (size_t)A + A;
    for (int c = 0; c < r->count; c++) {
        const int k = r->start + c;
        for (int t = 0; t < A; t++) s[t] = r->unilateral ? r->flags[(size_t)(k - 1) * A + t] : 1.0;
        int ntried = 0, last = 0; /* last: the set is final, step once more with it */
        for (;;) { /* without tyres (!r->coupled) the step's matrices are given: one step */
            if (r->coupled) assemble(r, lo, hi, c, s, r->h[k], C, K, F, J);
            int it = r->coupled ? step(r, lo, hi, J, C, K, F, k, ws, res)
                                : step(r, lo, hi, r->J + c * NN, r->C + c * NN, r->K + c * NN,
                                       r->F + (size_t)c * N, k, ws, res);
            if (it < 0) { if (it == -2) *res = SINGULAR_RES; failed = k; goto done; }
            r->iters[k - 1] = it;
            if (!r->unilateral || last) break;
            memcpy(tried + (size_t)ntried++ * A, s, sizeof(double) * A);
            tyre_flags(r, c, r->X + (size_t)k * N, r->Xd + (size_t)k * N, nw);
            int seen = -1; /* the latest of the sets tried that nw repeats */
            for (int q = ntried - 1; q >= 0 && seen < 0; q--) {
                seen = q;
                for (int t = 0; t < A; t++) if (tried[(size_t)q * A + t] != nw[t]) seen = -1;
            }
            if (seen == ntried - 1) break; /* nw is s, the set just stepped with: final */
            memcpy(s, nw, sizeof(double) * A);
            if (seen >= 0 || ntried == 8) {
                /* the active set cycles within the step: a tyre on in one of the sets and
                   off in another carries no force (F = max(0, .) = 0) */
                for (int q = 0; q < ntried; q++)
                    for (int t = 0; t < A; t++) s[t] = fmin(s[t], tried[(size_t)q * A + t]);
                last = 1;
            }
        }
        if (r->unilateral) memcpy(r->flags + (size_t)k * A, s, sizeof(double) * A);
    }
done:
    free(buf);
    free(lo);
    return failed;
}

/* K q + sum K3_ijkl q_j q_k q_l = F[t] at every load position t (r->count of them, F in r->F,
   q in r->X holding the linear solutions on entry), in place, by Newton position by position
   (as vbi.solve.static.static_newton_batch, which names a failure). Returns -1 or the first
   position that failed. */
int static_crossing(const struct run *r)
{
    const int n = r->n;
    int failed = -1;
    double *buf = calloc(7 * (size_t)n + 3 * (size_t)n * n, sizeof(double)); /* zeroed: qd = 0 */
    if (buf == NULL) return 0;
    double *Nq = buf, *zero = Nq + n, *R = zero + n, *stepv = R + n, *x = stepv + n;
    double *Kx = x + n, *dq = Kx + n, *dqd = dq + n * n, *Jm = dqd + n * n;
    for (int t = 0; t < r->count && failed < 0; t++) {
        memcpy(x, r->X + (size_t)t * n, sizeof(double) * n);
        failed = t; /* until Newton converges */
        for (int it = 0; it < r->max_iter; it++) {
            cubic(n, r->K3, r->K3, x, zero, Nq, dq, dqd); /* the C3 slot unused: qd = 0 */
            matvec(n, n, NULL, NULL, r->K0, x, Kx);
            for (int i = 0; i < n; i++) {
                R[i] = -(Kx[i] + Nq[i] - r->F[(size_t)t * n + i]);
                for (int j = 0; j < n; j++) Jm[i * n + j] = r->K0[i * n + j] + dq[i * n + j];
            }
            if (!solve(n, n, 0, NULL, Jm, R, stepv)) break;
            double big = 0.0, worst = 0.0;
            int finite = 1;
            for (int i = 0; i < n; i++) {
                x[i] += stepv[i];
                if (!isfinite(x[i])) finite = 0;
                big = fmax(big, fabs(x[i]));
                worst = fmax(worst, fabs(stepv[i]));
            }
            if (!finite) break;
            if (worst <= r->tol * fmax(big, 1e-300)) { failed = -1; break; }
        }
        if (failed < 0) memcpy(r->X + (size_t)t * n, x, sizeof(double) * n);
    }
    free(buf);
    return failed;
}
