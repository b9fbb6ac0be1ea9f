"""A run streams its output to a sink (afm_ehd.results.ResultSink): the solvers write no files (issue 32).

``afm_ehd.simulate(output=path)`` builds the HDF5 sink (afm_ehd.io.hdf5.ResultFile); any other object with
the protocol's methods receives the same chunks, in the order the protocol states."""
import numpy as np
import pytest

import afm_ehd as ae
from afm_ehd.io.hdf5 import ResultFile
from afm_ehd.results import ResultSink
from afm_ehd.solvers import time_domain

RIGID = ae.Scene(ae.Sphere(1e-5), ae.Fluid(1e-3), ae.RigidWall(), ae.Oscillation(1e-7, 1e-8, 1.0, cycles=3))


class ListSink:
    """Keeps every call it receives."""

    def __init__(self):
        self.calls = []

    def reserve(self):
        self.calls.append(("reserve",))

    def open(self, scene, component_names, profile_radii):
        self.calls.append(("open", scene, list(component_names), profile_radii))

    def append(self, *args, **kwargs):
        self.calls.append(("append", args, kwargs))

    def append_profile(self, time, pressure, deflection, gap):
        self.calls.append(("append_profile", time, pressure, deflection, gap))

    def close(self, stats):
        self.calls.append(("close", stats))

    def abandon(self):
        self.calls.append(("abandon",))


def test_a_sink_receives_the_result_in_chunks_in_the_protocols_order():
    sink = ListSink()
    assert isinstance(sink, ResultSink) and isinstance(ResultFile("x.h5"), ResultSink)
    res = time_domain.simulate(RIGID, samples=150, profile_times=[0.5, 2.0], sink=sink)
    kinds = [c[0] for c in sink.calls]
    # 451 samples: chunks of 200, 200 and the last 51 at the end; the profiles as they are taken
    assert kinds[:2] == ["reserve", "open"] and kinds[-2:] == ["close", "abandon"]
    assert [c for c in kinds if c == "append"] == ["append"] * 3
    assert kinds.count("append_profile") == 2
    _, scene, names, radii = sink.calls[1]
    assert scene is RIGID and names == list(res.component_names)
    np.testing.assert_array_equal(radii, res.profiles["r"])
    chunks = [c for c in sink.calls if c[0] == "append"]
    assert [len(c[1][0]) for c in chunks] == [200, 200, 51]
    series = ("time", "apex_height", "gap", "deflection", "force")
    for k, name in enumerate(series):  # bit for bit what the result holds
        np.testing.assert_array_equal(np.concatenate([c[1][k] for c in chunks]), getattr(res, name))
    for name in res.component_names:
        np.testing.assert_array_equal(np.concatenate([c[1][5][name] for c in chunks]), res.force_components[name])
    np.testing.assert_array_equal(np.concatenate([c[1][7] for c in chunks]), res.regime)
    profiles = [c for c in sink.calls if c[0] == "append_profile"]
    np.testing.assert_array_equal(np.concatenate([c[1] for c in profiles]), res.profiles["time"])
    np.testing.assert_array_equal(np.concatenate([c[2] for c in profiles]), res.profiles["pressure"])
    assert sink.calls[-2][1] is res.stats


def test_a_refusing_sink_stops_the_run_before_any_work(monkeypatch):
    class Refuses(ListSink):
        def reserve(self):
            raise FileExistsError("taken")

    def no_problem(*args, **kwargs):
        raise AssertionError("the run started")

    monkeypatch.setattr(time_domain, "Problem", no_problem)
    sink = Refuses()
    with pytest.raises(FileExistsError, match="taken"):
        time_domain.simulate(RIGID, samples=16, sink=sink)
    assert sink.calls == []
    # the arguments are checked first: a bad one is named before the sink is asked
    with pytest.raises(ValueError, match="samples"):
        time_domain.simulate(RIGID, samples=3, sink=sink)


def test_a_failed_sink_is_abandoned_and_the_run_hands_back_what_it_computed():
    class DiskFull(ListSink):
        def append(self, *args, **kwargs):
            if any(c[0] == "append" for c in self.calls):
                raise OSError(28, "No space left on device")
            super().append(*args, **kwargs)

    sink = DiskFull()
    with pytest.raises(OSError, match="No space") as info:
        time_domain.simulate(RIGID, samples=150, sink=sink)
    kinds = [c[0] for c in sink.calls]
    assert kinds == ["reserve", "open", "append", "abandon"]  # never closed, always abandoned
    part = info.value.partial
    assert part.stats.message.startswith("output file failed") and part.n_samples == 400
    np.testing.assert_array_equal(sink.calls[2][1][0], part.time[:200])


def test_simulate_output_is_the_file_sink(tmp_path):
    # afm_ehd.simulate(output=path) gives the file the sink writes: the same result as with no output
    path = tmp_path / "r.h5"
    res = ae.simulate(RIGID, samples=16, output=path)
    plain = ae.simulate(RIGID, samples=16)
    back = ae.read_result(path)
    for name in ("time", "gap", "force"):
        np.testing.assert_array_equal(getattr(back, name), getattr(res, name))
        np.testing.assert_array_equal(getattr(plain, name), getattr(res, name))
    with pytest.raises(TypeError, match="overwrite must be True or False, got 'no'"):
        ae.simulate(RIGID, overwrite="no")


def test_a_sink_that_is_not_one_and_a_file_name_that_is_not_one_are_refused(tmp_path):
    with pytest.raises(TypeError, match="sink must be a ResultSink .* got object"):
        time_domain.simulate(RIGID, sink=object())
    with pytest.raises(TypeError, match="path must be a file name .* got int 123"):
        ResultFile(123)
    with pytest.raises(TypeError, match="overwrite must be True or False, got 'yes'"):
        ResultFile(tmp_path / "r.h5", overwrite="yes")
    assert not (tmp_path / "r.h5").exists()
