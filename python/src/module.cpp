// The extension module slgp._slgp; the package python/slgp/__init__.py
// re-exports it with the Python-side helpers (docs/PYTHON.md).
#include "binding.h"

#include "slgp/engine/nn/cpu_features.h"

PYBIND11_MODULE(_slgp, m) {
  using namespace slgp::python;
  m.doc() = "SLGP Explorer: safe language-guided planning (the C++ core, from Python)";
  bind_errors(m);
  bind_maze(m);
  bind_env(m);
  bind_models(m);
  bind_planner(m);
  bind_commands(m);
  m.def("kernels", [] { return std::string(slgp::nn::kernel_isa_name(slgp::nn::kernel_isa())); },
        "The instruction set the dense-layer kernels run on (generic, avx2, avx512).");
}
