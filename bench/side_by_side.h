/* The generated functions a model's glue file hands to the C++ side-by-side benchmark
 * (bench/side_by_side.cpp, bench/side_by_side.py). Plain C, included from C99 and C++. */
#ifndef VDCB_SIDE_BY_SIDE_H
#define VDCB_SIDE_BY_SIDE_H

#ifdef __cplusplus
extern "C" {
#endif

typedef long long int vdcb_int;   /* casadi_int of the generated code (checked by the glue) */

typedef struct {
  const char* name;               /* vdcgen_inverse_dynamics, vdcgen_regressor, vdcgen_controller_step */
  int (*eval)(const double** arg, double** res, vdcb_int* iw, double* w, int mem);
  int (*work)(vdcb_int* sz_arg, vdcb_int* sz_res, vdcb_int* sz_iw, vdcb_int* sz_w);
  vdcb_int (*n_in)(void);
  vdcb_int (*n_out)(void);
  const vdcb_int* (*sparsity_in)(vdcb_int i);
  const vdcb_int* (*sparsity_out)(vdcb_int i);
  int (*checkout)(void);
  void (*release)(int mem);
} vdcb_function;

extern const vdcb_function vdcb_functions[];
extern const int vdcb_n_functions;

#ifdef __cplusplus
}
#endif
#endif
