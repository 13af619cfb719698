"""The FMU adapters keep a foreign thread's Python thread state from one FMI call to the next.

pythonfmu wraps every FMI call in PyGILState_Ensure/Release, as ctypes wraps a callback.  Called
from a thread that Python did not start (libcosim's and Ecos's workers), every call then gets a new
thread state, whose making and unmaking doubled the CPU time per step of the coupled system in
libcosim (docs/performance.md), unless the adapter's keep_thread_state keeps one: a
threading.local set in one call is still there in the next.  Here a C thread makes the calls, into
each FMU's own adapter module (from its extracted resources), in a child process.
"""

import shutil
import subprocess
import sys

import pytest
from fmpy import extract

C_SOURCE = r"""
#include <pthread.h>
typedef void (*call_t)(void);
static call_t the_call;
static int calls;
static void *loop(void *unused) { for (int i = 0; i < calls; i++) the_call(); return 0; }
int call_from_new_thread(call_t call, int n) {
    pthread_t t;
    the_call = call;
    calls = n;
    if (pthread_create(&t, 0, loop, 0) != 0) return -1;
    return pthread_join(t, 0);
}
"""

CHILD = r"""
import ctypes, importlib, sys, threading
lib = ctypes.CDLL(sys.argv[1])
sys.path.insert(0, sys.argv[2])
adapter = importlib.import_module(sys.argv[3])
for keep in (False, True):
    local, seen = threading.local(), []
    def call():
        if keep:
            adapter.keep_thread_state()
        seen.append(getattr(local, "seen", False))
        local.seen = True
    callback = ctypes.CFUNCTYPE(None)(call)
    assert lib.call_from_new_thread(callback, 3) == 0
    print(keep, seen)
"""


@pytest.fixture(scope="module")
def caller(tmp_path_factory):
    cc = shutil.which("cc") or shutil.which("gcc")
    if cc is None:
        pytest.fail("no C compiler (cc/gcc): the thread-state test needs one")
    d = tmp_path_factory.mktemp("caller")
    (d / "caller.c").write_text(C_SOURCE)
    subprocess.run([cc, "-shared", "-fPIC", "-O2", str(d / "caller.c"), "-o", str(d / "caller.so"), "-lpthread"],
                   check=True)
    return d / "caller.so"


@pytest.mark.parametrize("ident,module", [("EMA", "flap_ema_slave"), ("Linkage", "flap_linkage_slave")])
def test_a_foreign_thread_keeps_its_thread_state_between_calls(project_fmu, caller, tmp_path, ident, module):
    unzipped = extract(str(project_fmu(ident)), str(tmp_path / ident))
    p = subprocess.run([sys.executable, "-c", CHILD, str(caller), f"{unzipped}/resources", module],
                       capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr[-2000:]
    assert p.stdout.splitlines() == [
        "False [False, False, False]",  # pythonfmu's way alone: a new thread state per call
        "True [False, True, True]",  # kept from the first call on
    ]
