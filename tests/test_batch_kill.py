"""A batch whose client is killed (SIGINT, SIGKILL, or dies mid-write) resumes to the uninterrupted result."""
import os
import signal
import subprocess
import sys
import textwrap
import time

import pytest

import _batch_kinds
from afm_ehd.batch import BatchStore, run_batch
from test_batch import assert_same_stores

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
N_TASKS, KILL_AFTER = 6, 2

CHILD = textwrap.dedent("""
    import os, signal, sys
    # a shell's background job starts with SIGINT ignored, and Python then keeps it ignored: restore Ctrl-C
    signal.signal(signal.SIGINT, signal.default_int_handler)
    sys.path.insert(0, {here!r})
    import _batch_kinds
    from afm_ehd.batch import run_batch
    from afm_ehd.batch.store import BatchStore

    store, exit_at, mode = sys.argv[1], int(sys.argv[2]), sys.argv[3]
    if exit_at:  # die half-way through writing the exit_at-th record
        append, count = BatchStore._append, [0]

        def dying_append(self, frame):
            count[0] += 1
            if count[0] == exit_at + 1:          # the first frame is the store's own
                os.pwrite(self._fd, frame[:len(frame) // 2], self._end)
                os._exit(9)
            return append(self, frame)

        BatchStore._append = dying_append
    if __name__ == "__main__":
        summary = run_batch(_batch_kinds.slow_tasks({n}), store, parallel=mode == "dask", n_workers=2,
                            progress=False, callback=lambda task, out: print("stored", task.key, flush=True))
        print("torn", summary.torn, "skipped", summary.skipped, flush=True)
""").format(here=HERE, n=N_TASKS)


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    path = tmp_path_factory.mktemp("ref") / "ref.h5"
    run_batch(_batch_kinds.slow_tasks(N_TASKS), path, parallel=False, progress=False)
    return path


def _child(tmp_path, store, exit_at=0, mode="serial"):
    script = tmp_path / "child.py"
    script.write_text(CHILD)
    env = dict(os.environ, PYTHONPATH=ROOT, AFM_EHD_TEST_DELAY="0.3" if mode == "serial" else "1.0")
    return subprocess.Popen([sys.executable, str(script), str(store), str(exit_at), mode], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=env)


def _stored(lines):
    return [line.split()[1] for line in lines if line.startswith("stored")]


def _resume(store):
    """Re-run the batch in this process (no pause per task); the keys it stores and its summary."""
    stored = []
    summary = run_batch(_batch_kinds.slow_tasks(N_TASKS), store, parallel=False, progress=False,
                        callback=lambda task, out: stored.append(task.key))
    return stored, summary


@pytest.mark.parametrize("mode", ["serial", pytest.param("dask", marks=pytest.mark.slow)])
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM, signal.SIGKILL], ids=["SIGINT", "SIGTERM", "SIGKILL"])
def test_killed_client_resumes_to_the_uninterrupted_store(tmp_path, reference, sig, mode):
    if mode == "dask":
        pytest.importorskip("distributed")
    psutil = pytest.importorskip("psutil")
    store = tmp_path / "batch.h5"
    proc = _child(tmp_path, store, mode=mode)
    lines = []
    try:
        for line in proc.stdout:
            lines.append(line)
            if len(_stored(lines)) == KILL_AFTER:
                kids = psutil.Process(proc.pid).children(recursive=True)
                proc.send_signal(sig)          # the next tasks are being computed (they pause 0.3 or 1 s)
                break
        rest, err = proc.communicate(timeout=60)
    finally:
        proc.kill()
    deadline = time.monotonic() + 20           # worker processes notice their parent is gone and exit
    while any(k.is_running() and k.status() != psutil.STATUS_ZOMBIE for k in kids) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not [k for k in kids if k.is_running() and k.status() != psutil.STATUS_ZOMBIE]
    lines += rest.splitlines()
    first = _stored(lines)
    assert proc.returncode != 0 and KILL_AFTER <= len(first) < N_TASKS, (proc.returncode, lines, err)
    if sig == signal.SIGINT:
        assert "KeyboardInterrupt" in err
    if sig == signal.SIGTERM:       # a clean exit, with the status SIGTERM itself gives
        assert proc.returncode == 128 + signal.SIGTERM and "Traceback" not in err, (proc.returncode, err)
    with BatchStore.open(store) as st:
        assert sorted(st.keys()) == sorted(first) and not st.torn
    second, summary = _resume(store)
    assert (summary.torn, summary.skipped) == (0, len(first))
    assert sorted(first + second) == sorted(t.key for t in _batch_kinds.slow_tasks(N_TASKS))   # each stored once
    assert_same_stores(store, reference)


def test_write_torn_by_a_dying_client_is_ignored_and_redone(tmp_path, reference):
    store = tmp_path / "batch.h5"
    proc = _child(tmp_path, store, exit_at=3)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 9 and len(_stored(out.splitlines())) == 2, (out, err)
    with BatchStore.open(store) as st:
        assert st.discarded == 1 and st.damage[0].torn and len(st) == 2     # the third record is cut in half
    second, summary = _resume(store)
    assert (summary.torn, summary.skipped, len(second)) == (1, 2, N_TASKS - 2)
    assert_same_stores(store, reference)


def test_sigterm_handler_is_set_only_while_a_batch_runs_and_a_callers_is_kept(tmp_path):
    seen = []
    run_batch(_batch_kinds.slow_tasks(1), tmp_path / "a.h5", parallel=False, progress=False,
              callback=lambda task, out: seen.append(signal.getsignal(signal.SIGTERM)))
    assert seen[0] not in (signal.SIG_DFL, None) and signal.getsignal(signal.SIGTERM) is signal.SIG_DFL

    def mine(signum, frame):
        pass

    signal.signal(signal.SIGTERM, mine)
    try:
        run_batch(_batch_kinds.slow_tasks(1), tmp_path / "b.h5", parallel=False, progress=False,
                  callback=lambda task, out: seen.append(signal.getsignal(signal.SIGTERM)))
        assert seen[1] is mine and signal.getsignal(signal.SIGTERM) is mine
    finally:
        signal.signal(signal.SIGTERM, signal.SIG_DFL)
