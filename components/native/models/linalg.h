/* Small dense linear algebra for the C models' set-up (row-major, no allocation: the caller
   passes the scratch). Nothing here is on a step's hot path. */
#ifndef QL_LINALG_H
#define QL_LINALG_H

/* A x = b for n x n A (overwritten by its elimination), x replacing b; Gaussian elimination with
   partial pivoting; perm: n doubles of scratch. 0 ok, 1 when a pivot is exactly zero (numpy.linalg.solve's
   LinAlgError). */
int ql_solve(double *A, double *b, int n, double *perm);

/* Ainv = A^-1 (LU with partial pivoting, as numpy.linalg.inv); work: n*n + 2n doubles. 0 ok, 1 singular. */
int ql_inverse(const double *A, double *Ainv, int n, double *work);

/* Eigen-decomposition of a symmetric n x n A by cyclic Jacobi rotations: w the eigenvalues in
   ascending order, V (n x n) the orthonormal eigenvectors as columns, in w's order; for n = 3 the
   first column's sign makes det V = +1. Only A's lower triangle is read (as numpy.linalg.eigh).
   work: n*n doubles. */
void ql_sym_eigen(const double *A, int n, double *w, double *V, double *work);

/* Singular values of the m x n A (one-sided Jacobi on its rows: accurate also for the small ones,
   which decide a rank), in s[0 .. min(m, n)-1], descending. work: m*n doubles. */
void ql_singular_values(const double *A, int m, int n, double *s, double *work);

#endif
