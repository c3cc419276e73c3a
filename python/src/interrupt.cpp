// Ctrl-C during a C++ call from Python (binding.h, InterruptScope): the
// program's interrupt token is set by a handler installed for the call, and
// the call's Cancelled becomes KeyboardInterrupt.
#include <csignal>
#include <exception>

#include "binding.h"
#include "cli_common.h"

namespace slgp::python {

CancelToken& python_cancel_token() { return app::interrupt_token(); }

namespace {
// Guarded by the GIL: scopes are made and destroyed with it held.
int depth = 0;
struct sigaction python_handler {};

extern "C" void on_sigint(int) { app::interrupt_token().requested = true; }
}  // namespace

InterruptScope::InterruptScope() {
  if (depth++ > 0) return;
  python_cancel_token().requested = false;
  struct sigaction ours {};
  ours.sa_handler = on_sigint;
  sigemptyset(&ours.sa_mask);
  sigaction(SIGINT, &ours, &python_handler);
}

InterruptScope::~InterruptScope() {
  if (--depth > 0) return;
  sigaction(SIGINT, &python_handler, nullptr);
  if (python_cancel_token().cancelled()) {
    python_cancel_token().requested = false;
    // The call finished (or failed otherwise) before it saw the signal: Python gets it now.
    if (std::uncaught_exceptions() == 0) PyErr_SetInterrupt();
  }
}

}  // namespace slgp::python
