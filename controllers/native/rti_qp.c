/* The RTI QP of controllers.mpc.NMPC, solved by HPIPM directly in OCP form, with the
 * elimination of dx_0 and partial condensing split as acados splits them: the preparation
 * phase sets the stage matrices and vectors, removes dx_0 from the matrices
 * (d_ocp_qp_reduce_eq_dof_lhs) and condenses them (d_part_cond_qp_cond_lhs); the feedback
 * phase sets the initial-state bound (the only place x0 enters), eliminates dx_0 from the
 * vectors, condenses them, runs the IPM, expands the solution and puts dx_0 back.
 *
 * The QP data come from the CasADi function rti_prep_ocp (linearisation, gaps, gradient and
 * bounds at the iterate), whose generated C code is prepended to this file at build time, so
 * the preparation runs without a single Python-level copy.
 *
 * Built at first use against the HPIPM and BLASFEO that ship with casadi (the libraries
 * casadi's own HPIPM plugin uses, so no second copy is loaded), or against a renamed copy of
 * casadi's HPIPM relinked to acados' BLASFEO (MPCConfig.blasfeo, controllers/acados_libs.py),
 * cached by hash (auv_gym._build). HPIPM: G. Frison and M. Diehl, "HPIPM: a high-performance quadratic
 * programming framework for model predictive control", IFAC-PapersOnLine 53(2), 2020.
 *
 * QP (one RTI step, in the deviations dx_k, du_k from the iterate):
 *   min  sum_k 1/2 dx_k' Q_k dx_k + q_k' dx_k + 1/2 du_k' R_k du_k + r_k' du_k  (+ stage N)
 *   s.t. dx_{k+1} = A_k dx_k + B_k du_k + b_k,  lbu_k <= du_k <= ubu_k,  dx_0 = x0 - X_0
 * Q_k, R_k diagonal (the Gauss-Newton Hessian of eq. (12a)); matrices column-major.
 */
#include <stdlib.h>
#include <string.h>

#include <hpipm_d_ocp_qp.h>
#include <hpipm_d_ocp_qp_dim.h>
#include <hpipm_d_ocp_qp_ipm.h>
#include <hpipm_d_ocp_qp_red.h>
#include <hpipm_d_ocp_qp_sol.h>
#include <hpipm_d_part_cond.h>

#include <blasfeo_processor_features.h>

typedef struct {
  int N, N2, nx, nu;
  struct d_ocp_qp_dim dim, dim_red, dim2;
  struct d_ocp_qp qp, qp_red, qp2;
  struct d_ocp_qp_sol sol, sol_red, sol2;
  struct d_ocp_qp_reduce_eq_dof_arg red_arg;
  struct d_ocp_qp_reduce_eq_dof_ws red_ws;
  struct d_ocp_qp_ipm_arg arg;
  struct d_ocp_qp_ipm_ws ws;
  struct d_part_cond_qp_arg cond_arg;
  struct d_part_cond_qp_ws cond_ws;
  int *block_size;
  void *mem[15];
  double *work;             /* nx*nx scratch for diagonal matrices */
  double *data;   /* one block holding rti_prep_ocp's 7 outputs: */
  double *out[7]; /* A, B, b, q, r, lbu, ubu (see rti_qp_prepare) */
  const double **in_ptrs; /* rti_prep_ocp's argument and result arrays (sz_arg, sz_res: */
  double **out_ptrs;      /* CasADi uses the entries past its own for nested calls) */
  casadi_int *iw;
  double *w;
} rti_qp;

static void *alloc(rti_qp *s, int slot, size_t size) {
  s->mem[slot] = calloc(1, size ? size : 1);
  return s->mem[slot];
}

void rti_qp_free(rti_qp *s) {
  if (!s) return;
  for (int i = 0; i < 15; i++) free(s->mem[i]);
  free(s->block_size);
  free(s->work);
  free(s->data);
  free(s->in_ptrs);
  free(s->out_ptrs);
  free(s->iw);
  free(s->w);
  free(s);
}

static void set_diag(rti_qp *s, int stage, const double *d, int n, int which);

/* mode: 0 SPEED_ABS, 1 SPEED, 2 BALANCE, 3 ROBUST (enum hpipm_mode); N2 = N: no condensing;
 * mu0: the IPM's initial barrier parameter (acados sets 1, see controllers/hpipm_qp.py).
 * Qd: (N+1)*nx, Rd: N*nu diagonals of the (constant Gauss-Newton) Hessian, set once. */
rti_qp *rti_qp_create(int N, int nx, int nu, int N2, int mode, int iter_max, double mu0,
                      double *Qd, double *Rd) {
  rti_qp *s = calloc(1, sizeof(rti_qp));
  if (!s) return 0;
  s->N = N;
  s->N2 = N2;
  s->nx = nx;
  s->nu = nu;
  /* per-stage dimensions nx, nu, nbx, nbu, ng, ns in one block */
  int *dims = calloc((size_t)6 * (N + 1), sizeof(int));
  int *vnx = dims, *vnu = dims + (N + 1), *vnbx = dims + 2 * (N + 1);
  int *vnbu = dims + 3 * (N + 1), *vng = dims + 4 * (N + 1), *vns = dims + 5 * (N + 1);
  for (int k = 0; k <= N; k++) {
    vnx[k] = nx;
    vnu[k] = k < N ? nu : 0;
    vnbu[k] = vnu[k];
  }
  vnbx[0] = nx; /* dx_0 fixed by lbx = ubx */
  d_ocp_qp_dim_create(N, &s->dim, alloc(s, 0, d_ocp_qp_dim_memsize(N)));
  d_ocp_qp_dim_set_all(vnx, vnu, vnbx, vnbu, vng, vns, &s->dim);
  d_ocp_qp_dim_set_nbxe(0, nx, &s->dim); /* ... as an equality */
  d_ocp_qp_create(&s->dim, &s->qp, alloc(s, 1, d_ocp_qp_memsize(&s->dim)));
  d_ocp_qp_sol_create(&s->dim, &s->sol, alloc(s, 2, d_ocp_qp_sol_memsize(&s->dim)));
  int *idxbx = calloc(nx, sizeof(int)), *idxbu = calloc(nu, sizeof(int));
  for (int i = 0; i < nx; i++) idxbx[i] = i;
  for (int i = 0; i < nu; i++) idxbu[i] = i;
  d_ocp_qp_set_idxbx(0, idxbx, &s->qp);
  d_ocp_qp_set_idxbxe(0, idxbx, &s->qp);
  for (int k = 0; k < N; k++) d_ocp_qp_set_idxbu(k, idxbu, &s->qp);
  free(idxbx);
  free(idxbu);

  /* dx_0 is eliminated before condensing (HPIPM's reduce_eq_dof on the idxbxe bounds), as
   * acados' partial condensing does (acados/ocp_qp/ocp_qp_partial_condensing.c): the IPM
   * then sees the input bounds only, instead of lbx = ubx as a pair of inequalities with
   * no interior between them (3 or 4 iterations per QP of paper-sim with them, acados' 2
   * without them and mu0 = 1). Stages 1..N are aliased, not copied (alias_unchanged, as
   * acados); the duals are not restored (never read here). */
  d_ocp_qp_dim_create(N, &s->dim_red, alloc(s, 10, d_ocp_qp_dim_memsize(N)));
  d_ocp_qp_dim_reduce_eq_dof(&s->dim, &s->dim_red);
  d_ocp_qp_create(&s->dim_red, &s->qp_red, alloc(s, 11, d_ocp_qp_memsize(&s->dim_red)));
  d_ocp_qp_sol_create(&s->dim_red, &s->sol_red, alloc(s, 12, d_ocp_qp_sol_memsize(&s->dim_red)));
  d_ocp_qp_reduce_eq_dof_arg_create(&s->red_arg,
                                    alloc(s, 13, d_ocp_qp_reduce_eq_dof_arg_memsize()));
  d_ocp_qp_reduce_eq_dof_arg_set_default(&s->red_arg);
  int one = 1, zero = 0;
  d_ocp_qp_reduce_eq_dof_arg_set_alias_unchanged(&one, &s->red_arg);
  d_ocp_qp_reduce_eq_dof_arg_set_comp_dual_sol_eq(&zero, &s->red_arg);
  d_ocp_qp_reduce_eq_dof_arg_set_comp_dual_sol_ineq(&zero, &s->red_arg);
  d_ocp_qp_reduce_eq_dof_ws_create(&s->dim, &s->red_ws,
                                   alloc(s, 14, d_ocp_qp_reduce_eq_dof_ws_memsize(&s->dim)));

  struct d_ocp_qp_dim *solve_dim = &s->dim_red;
  if (N2 < N) {
    s->block_size = calloc(N2 + 1, sizeof(int));
    d_part_cond_qp_compute_block_size(N, N2, s->block_size);
    d_ocp_qp_dim_create(N2, &s->dim2, alloc(s, 3, d_ocp_qp_dim_memsize(N2)));
    d_part_cond_qp_compute_dim(&s->dim_red, s->block_size, &s->dim2);
    d_part_cond_qp_arg_create(N2, &s->cond_arg, alloc(s, 4, d_part_cond_qp_arg_memsize(N2)));
    d_part_cond_qp_arg_set_default(&s->cond_arg);
    d_part_cond_qp_ws_create(
        &s->dim_red, s->block_size, &s->dim2, &s->cond_arg, &s->cond_ws,
        alloc(s, 5,
              d_part_cond_qp_ws_memsize(&s->dim_red, s->block_size, &s->dim2, &s->cond_arg)));
    d_ocp_qp_create(&s->dim2, &s->qp2, alloc(s, 6, d_ocp_qp_memsize(&s->dim2)));
    d_ocp_qp_sol_create(&s->dim2, &s->sol2, alloc(s, 7, d_ocp_qp_sol_memsize(&s->dim2)));
    solve_dim = &s->dim2;
  }
  d_ocp_qp_ipm_arg_create(solve_dim, &s->arg, alloc(s, 8, d_ocp_qp_ipm_arg_memsize(solve_dim)));
  d_ocp_qp_ipm_arg_set_default((enum hpipm_mode)mode, &s->arg);
  d_ocp_qp_ipm_arg_set_iter_max(&iter_max, &s->arg);
  d_ocp_qp_ipm_arg_set_mu0(&mu0, &s->arg);
  d_ocp_qp_ipm_ws_create(solve_dim, &s->arg, &s->ws,
                         alloc(s, 9, d_ocp_qp_ipm_ws_memsize(solve_dim, &s->arg)));
  s->work = calloc((size_t)(nx > nu ? nx : nu) * (nx > nu ? nx : nu), sizeof(double));
  for (int k = 0; k <= N; k++) {
    set_diag(s, k, Qd + (size_t)k * nx, nx, 0);
    if (k < N) set_diag(s, k, Rd + (size_t)k * nu, nu, 1);
  }
  size_t sizes[7] = {(size_t)N * nx * nx, (size_t)N * nx * nu, (size_t)N * nx,
                     (size_t)(N + 1) * nx, (size_t)N * nu, (size_t)N * nu, (size_t)N * nu};
  size_t total = 0;
  for (int i = 0; i < 7; i++) total += sizes[i];
  s->data = calloc(total, sizeof(double));
  total = 0;
  for (int i = 0; i < 7; i++) {
    s->out[i] = s->data + total;
    total += sizes[i];
  }
  casadi_int sz_arg, sz_res, sz_iw, sz_w;
  rti_prep_ocp_work(&sz_arg, &sz_res, &sz_iw, &sz_w);
  s->in_ptrs = calloc(sz_arg + 1, sizeof(double *));
  s->out_ptrs = calloc(sz_res + 1, sizeof(double *));
  s->iw = calloc(sz_iw + 1, sizeof(casadi_int));
  s->w = calloc(sz_w + 1, sizeof(double));
  for (int i = 0; i < 7; i++) s->out_ptrs[i] = s->out[i];
  free(dims);
  return s;
}

static void set_diag(rti_qp *s, int stage, const double *d, int n, int which) {
  memset(s->work, 0, sizeof(double) * n * n);
  for (int i = 0; i < n; i++) s->work[i * n + i] = d[i];
  if (which == 0)
    d_ocp_qp_set_Q(stage, s->work, &s->qp);
  else
    d_ocp_qp_set_R(stage, s->work, &s->qp);
}

/* Preparation: the QP data at the iterate (rti_prep_ocp on X (N+1)*nx, U N*nu, the
 * disturbances D N*nu, the references (N+1)*nx and control references N*nu, all stage after
 * stage), handed to HPIPM, which condenses the matrices. Returns rti_prep_ocp's status. */
int rti_qp_prepare(rti_qp *s, const double *X, const double *U, const double *D,
                   const double *refs, const double *urefs) {
  int N = s->N, nx = s->nx, nu = s->nu;
  const double *in[5] = {X, U, D, refs, urefs};
  for (int i = 0; i < 5; i++) s->in_ptrs[i] = in[i];
  int flag = rti_prep_ocp(s->in_ptrs, s->out_ptrs, s->iw, s->w, 0);
  if (flag) return flag;
  double *A = s->out[0], *B = s->out[1], *b = s->out[2], *q = s->out[3], *r = s->out[4];
  double *lbu = s->out[5], *ubu = s->out[6];
  for (int k = 0; k < N; k++) {
    d_ocp_qp_set_A(k, A + (size_t)k * nx * nx, &s->qp);
    d_ocp_qp_set_B(k, B + (size_t)k * nx * nu, &s->qp);
    d_ocp_qp_set_b(k, b + (size_t)k * nx, &s->qp);
    d_ocp_qp_set_q(k, q + (size_t)k * nx, &s->qp);
    d_ocp_qp_set_r(k, r + (size_t)k * nu, &s->qp);
    d_ocp_qp_set_lbu(k, lbu + (size_t)k * nu, &s->qp);
    d_ocp_qp_set_ubu(k, ubu + (size_t)k * nu, &s->qp);
  }
  d_ocp_qp_set_q(N, q + (size_t)N * nx, &s->qp);
  d_ocp_qp_reduce_eq_dof_lhs(&s->qp, &s->qp_red, &s->red_arg, &s->red_ws);
  if (s->N2 < N) d_part_cond_qp_cond_lhs(&s->qp_red, &s->qp2, &s->cond_arg, &s->cond_ws);
  return 0;
}

/* Feedback: dx0 = x0 - X_0; solve; dx: (N+1)*nx, du: N*nu. Returns HPIPM's status (0 =
 * success) and the iterations in *iters. */
int rti_qp_feedback(rti_qp *s, double *dx0, double *dx, double *du, int *iters) {
  int N = s->N, nx = s->nx, nu = s->nu, status;
  d_ocp_qp_set_lbx(0, dx0, &s->qp);
  d_ocp_qp_set_ubx(0, dx0, &s->qp);
  d_ocp_qp_reduce_eq_dof_rhs(&s->qp, &s->qp_red, &s->red_arg, &s->red_ws);
  if (s->N2 < N) {
    d_part_cond_qp_cond_rhs(&s->qp_red, &s->qp2, &s->cond_arg, &s->cond_ws);
    d_ocp_qp_ipm_solve(&s->qp2, &s->sol2, &s->arg, &s->ws);
    d_part_cond_qp_expand_sol(&s->qp_red, &s->sol2, &s->sol_red, &s->cond_arg, &s->cond_ws);
  } else {
    d_ocp_qp_ipm_solve(&s->qp_red, &s->sol_red, &s->arg, &s->ws);
  }
  d_ocp_qp_restore_eq_dof(&s->qp, &s->sol_red, &s->sol, &s->red_arg, &s->red_ws);
  d_ocp_qp_ipm_get_status(&s->ws, &status);
  d_ocp_qp_ipm_get_iter(&s->ws, iters);
  for (int k = 0; k <= N; k++) d_ocp_qp_sol_get_x(k, &s->sol, dx + (size_t)k * nx);
  for (int k = 0; k < N; k++) d_ocp_qp_sol_get_u(k, &s->sol, du + (size_t)k * nu);
  return status;
}

/* The last preparation's QP data (0 A, 1 B, 2 b, 3 q, 4 r, 5 lbu, 6 ubu), for tests. */
double *rti_qp_data(rti_qp *s, int which) { return which >= 0 && which < 7 ? s->out[which] : 0; }

/* The instruction sets that the BLASFEO this library and its HPIPM resolved to was built for
 * (" AVX2 FMA"; "" for BLASFEO's generic C build); features holds >= 64 chars. */
void rti_qp_blasfeo(char *features) { blasfeo_processor_library_string(features); }
