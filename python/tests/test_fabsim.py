"""Tests of the fabsim Python module (docs/python.md), run by ctest as python.pytest.

Run by hand:  PYTHONPATH=build/python python3 -m pytest -q python/tests
"""
import copy
import gc
import json
import os
import pathlib
import signal
import threading

import numpy as np
import pytest

import fabsim

EXAMPLES = pathlib.Path(__file__).resolve().parents[2] / "examples"
GRAVITY = 9.81

# A vertical fountain: the idea of examples/fab_source_sink.json with the nozzle's material
# moving straight up, and the nozzle's top face and sides on the particle lattice (dx / 2 apart
# at 8 particles per cell), so that the flux through it is a closed form.
NOZZLE_SPEED = 2.0  # m/s, up
NOZZLE_MIN, NOZZLE_MAX = (0.25, 0.375, -0.5), (0.5, 0.625, 0.25)
FOUNTAIN = {
    "version": 1,
    "description": "a vertical source FAB",
    "domain": {"min": [0, 0, 0], "max": [1, 1, 1], "voxel_size": 1 / 16},
    "time": {"fps": 24, "frames": 12},
    "fabs": [{
        "name": "nozzle",
        "shape": {"type": "box", "min": list(NOZZLE_MIN), "max": list(NOZZLE_MAX)},
        "material": {"type": "constant", "velocity": [0, 0, NOZZLE_SPEED]},
    }],
}


def fountain(**time):
    scene = copy.deepcopy(FOUNTAIN)
    scene["time"].update(time)
    return fabsim.Scene.from_dict(scene)


def coarse_example(name, voxel_size, frames):
    """An example scene file at a coarser voxel size and fewer frames (relative files resolve
    against examples/)."""
    scene = json.loads((EXAMPLES / name).read_text())
    scene["domain"]["voxel_size"] = voxel_size
    scene["domain"].pop("resolution", None)
    scene["time"]["frames"] = frames
    return fabsim.Scene.from_dict(scene, base_dir=EXAMPLES)


def read_stats(out):
    return [json.loads(line) for line in (out / "stats.jsonl").read_text().splitlines()]


# --- scenes and errors ------------------------------------------------------------------------

def test_scene_from_file_has_the_file_s_settings():
    scene = fabsim.Scene.from_file(EXAMPLES / "fab_source_sink.json")
    assert scene.fab_names == ["nozzle", "basin"]
    assert scene.dx == pytest.approx(0.03125)
    assert scene.resolution == (64, 32, 40)
    assert scene.fps == 24 and scene.frames == 72
    resolved = scene.to_dict()
    assert resolved["domain"]["voxel_size"] == pytest.approx(0.03125)
    assert fabsim.Scene.from_dict(resolved).resolution == scene.resolution  # reads back
    checks = scene.validate()
    assert checks["memory"]["total"] > 0 and checks["warnings"] == []


def test_a_bad_field_raises_input_error_naming_it():
    bad = copy.deepcopy(FOUNTAIN)
    bad["domain"]["voxel_size"] = -0.1
    with pytest.raises(fabsim.InputError) as e:
        fabsim.Scene.from_dict(bad)
    assert isinstance(e.value, ValueError)
    assert e.value.json_path == "domain.voxel_size"
    assert "domain.voxel_size" in str(e.value)

    bad = copy.deepcopy(FOUNTAIN)
    bad["fabs"][0]["shape"]["typo"] = 1
    with pytest.raises(fabsim.InputError) as e:
        fabsim.Scene.from_dict(bad)
    assert e.value.json_path.startswith("fabs[0].shape")


def test_a_value_json_cannot_hold_raises_input_error_with_its_place():
    bad = copy.deepcopy(FOUNTAIN)
    bad["fabs"][0]["material"]["velocity"] = [0, 0, float("nan")]
    with pytest.raises(fabsim.InputError) as e:
        fabsim.Scene.from_dict(bad)
    assert e.value.json_path == "fabs[0].material.velocity[2]"
    bad["fabs"][0]["material"]["velocity"] = {0, 1}
    with pytest.raises(fabsim.InputError, match="set"):
        fabsim.Scene.from_dict(bad)


def test_numpy_values_read_as_numbers_and_lists():
    scene = copy.deepcopy(FOUNTAIN)
    scene["domain"]["max"] = np.array([1.0, 1.0, 1.0])
    scene["domain"]["voxel_size"] = np.float64(1 / 16)
    assert fabsim.Scene.from_dict(scene).resolution == (16, 16, 16)


def test_a_missing_file_raises_input_error_with_the_file_name(tmp_path):
    missing = tmp_path / "nope.json"
    with pytest.raises(fabsim.InputError) as e:
        fabsim.Scene.from_file(missing)
    assert e.value.json_path == str(missing)


# --- a FAB source against its flux --------------------------------------------------------------

def test_source_fab_emits_its_flux_and_its_particles_carry_it():
    scene = fountain(frames=12)
    sim = fabsim.Simulation(scene)
    assert len(sim) == 0  # no initial liquid: every particle comes from the nozzle
    frames = [sim.advance_frame() for _ in range(scene.frames)]

    # Flux through the top face (the only face the material leaves by; the sides are parallel
    # to it, the bottom is below the domain): Q = v A, over T = frames / fps.
    area = (NOZZLE_MAX[0] - NOZZLE_MIN[0]) * (NOZZLE_MAX[1] - NOZZLE_MIN[1])
    duration = scene.frames / scene.fps
    expected = NOZZLE_SPEED * area * duration
    sourced = sum(f["fabs"][0]["sourced_volume"] for f in frames)
    # Seeding carries a lattice of spacing h = dx / 2 with the material and emits each lattice
    # point once as it crosses the face; the face is lattice-aligned, so the count is exact up to
    # the one layer of points (A h of volume) in the crossing at time T.
    layer = area * scene.dx / 2
    assert abs(sourced - expected) <= layer + 1e-12, (sourced, expected)

    # Bookkeeping: the particles are exactly those seeded minus those deleted, all from FAB 0.
    counts = [f["particles"] for f in frames]
    assert counts[-1] == sum(f["seeded"] - f["deleted"] for f in frames)
    assert counts[0] > 0 and counts[3] > counts[0]  # the jet grows while it rises (0.2 s)
    assert np.all(sim.source_fab() == 0)
    births = sim.birth_times()
    assert np.all((births > 0) & (births <= sim.time + 1e-12))
    assert np.unique(sim.ids()).size == len(sim)

    # No particle is left inside the FAB (material there is prescribed, not simulated), and all
    # are in the domain.
    x = sim.positions()
    inside = np.all((x > NOZZLE_MIN) & (x < NOZZLE_MAX), axis=1)
    assert not inside.any()
    lo, hi = scene.domain
    assert np.all((x >= lo) & (x <= hi))

    stats = sim.stats()
    assert stats["particles"] == len(sim) and stats["frame"] == scene.frames


def test_tank_at_rest_pressure_grid_is_hydrostatic():
    scene = coarse_example("tank_at_rest.json", 1 / 16, 2)
    sim = fabsim.Simulation(scene)
    for _ in range(scene.frames):
        sim.advance_frame()
    p = sim.pressure()
    assert p.shape == scene.resolution
    depth = 0.5  # the example's water top
    nz_liquid = int(depth / scene.dx) - 2  # cells at least two below the surface
    z = (np.arange(nz_liquid) + 0.5) * scene.dx
    expected = 1000.0 * GRAVITY * (depth - z)
    # The particle surface places the free surface within half a cell of the water's top, so
    # each cell's depth, and its pressure, is known to rho g dx / 2.
    error = np.abs(p[:, :, :nz_liquid] - expected[None, None, :])
    assert error.max() <= 1000.0 * GRAVITY * scene.dx / 2
    assert np.all(sim.liquid_phi()[:, :, :nz_liquid] < 0)


def test_advance_frame_ends_on_the_next_frame_boundary_after_a_step():
    # From part-way into a frame (after step) advance_frame finishes that frame, so the
    # frames stay on the grid the outputs are numbered by (docs/python.md).
    scene = coarse_example("tank_at_rest.json", 1 / 16, 3)
    sim = fabsim.Simulation(scene)
    sim.step(0.01)
    first = sim.advance_frame()
    assert sim.time == pytest.approx(1 / scene.fps, abs=1e-12)
    assert first["frame"] == 1
    sim.advance_frame()
    assert sim.time == pytest.approx(2 / scene.fps, abs=1e-12)


# --- zero-copy views ------------------------------------------------------------------------------

def test_particle_views_share_the_simulation_s_memory():
    sim = fabsim.Simulation(coarse_example("dam_break.json", 1 / 16, 1))
    v, w = sim.velocities(), sim.velocities()
    assert v.shape == (len(sim), 3) and v.dtype == np.float32
    assert np.shares_memory(v, w) and not v.flags.owndata and v.base is sim
    v[0, 2] = 0.5
    assert w[0, 2] == 0.5  # written through, seen by the second view
    v[:] = 0.0
    assert not sim.velocities().any()
    c = sim.affine()
    assert c.shape == (len(sim), 3, 3) and c.dtype == np.float32  # APIC is the default transfer
    assert np.shares_memory(c, sim.affine())
    # Positions are stored relative to the domain's origin: absolute float64 copies, read-only,
    # and written back with set_positions (to float32 rounding).
    x = sim.positions()
    assert x.shape == (len(sim), 3) and x.dtype == np.float64 and not x.flags.writeable
    assert not np.shares_memory(x, sim.positions())
    moved = x.copy()
    moved[0, 2] += 0.01
    sim.set_positions(moved)
    assert abs(sim.positions()[0, 2] - moved[0, 2]) <= 1e-6
    assert np.array_equal(sim.positions()[1:], x[1:])
    with pytest.raises(fabsim.InputError) as e:
        sim.set_positions(moved[1:])
    assert e.value.json_path == "positions"
    moved[3, 1] = np.nan
    with pytest.raises(fabsim.InputError):
        sim.set_positions(moved)
    ids = sim.ids()
    assert ids.dtype == np.int64 and not ids.flags.writeable
    with pytest.raises(ValueError):
        ids[0] = 7


def test_grid_views_share_memory_in_x_fastest_order():
    sim = fabsim.Simulation(coarse_example("dam_break.json", 1 / 16, 1))
    sim.advance_frame()
    phi = sim.liquid_phi()
    nx, ny, nz = sim.resolution
    assert phi.shape == (nx, ny, nz) and phi.flags.f_contiguous and not phi.flags.writeable
    assert np.shares_memory(phi, sim.liquid_phi()) and phi.base is sim
    assert sim.face_velocity(0).shape == (nx + 1, ny, nz)
    assert sim.face_velocity(2).shape == (nx, ny, nz + 1)
    assert sim.solid_phi().shape == (nx + 1, ny + 1, nz + 1)
    # [i, j, k] indexes cell (i, j, k): the dam's column (x < 0.4, z < 0.6) has barely started
    # to fall after one frame, so the bottom cells at small x are liquid, the top ones air.
    assert phi[0, ny // 2, 0] < 0 and phi[0, ny // 2, -1] > 0 and phi[-1, ny // 2, -1] > 0
    with pytest.raises(fabsim.InputError) as e:
        sim.face_velocity(3)
    assert e.value.json_path == "axis"


def test_a_view_keeps_its_simulation_alive():
    view = fabsim.Simulation(coarse_example("dam_break.json", 1 / 16, 1)).velocities()
    gc.collect()
    assert isinstance(view.base, fabsim.Simulation)
    assert np.isfinite(view).all() and view.shape[0] > 0


# --- runs to disk ---------------------------------------------------------------------------------

def test_run_writes_a_fab_example_s_frames_and_summary(tmp_path):
    scene = coarse_example("fab_source_sink.json", 0.0625, 2)
    calls = []
    summary = fabsim.run(scene, tmp_path / "out", threads=1, progress=calls.append)
    out = tmp_path / "out"
    assert summary["status"] == "complete" and summary["frames_written"] == 2
    stats = read_stats(out)
    assert [s["frame"] for s in stats] == [0, 1, 2]
    assert summary["particles"] == stats[-1]["particles"] > 0
    for frame in range(3):
        assert (out / "particles" / f"particles.{frame:04d}.vdb").is_file()
        assert (out / "preview" / f"preview.{frame:04d}.png").is_file()
    assert json.loads((out / "summary.json").read_text())["status"] == "complete"
    # The callback saw every substep of both frames, in order.
    assert calls and {c["frame"] for c in calls} == {1, 2}
    assert sum(1 for c in calls) == summary["substeps"]
    assert calls[-1]["done"] == pytest.approx(1.0)
    with pytest.raises(fabsim.InputError):  # a used folder is refused without overwrite
        fabsim.run(scene, out)
    assert fabsim.run(scene, out, overwrite=True, frames=1)["frames_written"] == 1


def test_progress_returning_false_stops_after_the_frame(tmp_path):
    summary = fabsim.run(fountain(frames=5), tmp_path, progress=lambda p: False)
    assert summary["status"] == "interrupted" and summary["frames_written"] == 1
    assert [s["frame"] for s in read_stats(tmp_path)] == [0, 1]
    # A false NumPy boolean (a comparison's result) stops the same way; it was ignored.
    again = fabsim.run(fountain(frames=5), tmp_path / "numpy", progress=lambda p: np.float64(p["done"]) > 2.0)
    assert again["status"] == "interrupted" and again["frames_written"] == 1


def test_keyboard_interrupt_in_progress_stops_after_the_frame_and_is_raised(tmp_path):
    calls = []

    def interrupt_once(p):  # as one Ctrl-C: raised in the first call only
        calls.append(p)
        if len(calls) == 1:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        fabsim.run(fountain(frames=5), tmp_path, progress=interrupt_once)
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["status"] == "interrupted" and summary["frames_written"] == 1
    assert [s["frame"] for s in read_stats(tmp_path)] == [0, 1]
    assert calls[-1]["frame_fraction"] == pytest.approx(1.0)  # the frame was finished


def test_ctrl_c_during_a_run_stops_after_the_frame(tmp_path):
    # A real SIGINT, sent by another thread while the run holds no GIL (started at the first
    # substep, so that it lands inside the run): Python's handler runs at the run's next substep
    # and raises KeyboardInterrupt there; the callback itself never raises.
    sender = threading.Thread(target=os.kill, args=(os.getpid(), signal.SIGINT))

    def start_sender(p):
        if not sender.is_alive() and sender.ident is None:
            sender.start()

    frames = 48
    with pytest.raises(KeyboardInterrupt):
        fabsim.run(fountain(frames=frames), tmp_path / "out", progress=start_sender)
    sender.join()
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["status"] == "interrupted" and 1 <= summary["frames_written"] < frames
    assert [s["frame"] for s in read_stats(tmp_path / "out")] == list(range(summary["frames_written"] + 1))


def test_a_second_keyboard_interrupt_stops_at_once(tmp_path):
    def interrupt(p):
        raise KeyboardInterrupt

    # The fountain's first frame takes several substeps (2 m/s at dx = 1/16 m, CFL 1), so the
    # second call lands inside frame 1, which is discarded.
    with pytest.raises(KeyboardInterrupt):
        fabsim.run(fountain(frames=5), tmp_path, progress=interrupt)
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["status"] == "aborted" and summary["frames_written"] == 0
    assert [s["frame"] for s in read_stats(tmp_path)] == [0]


def test_another_exception_in_progress_aborts_and_is_raised(tmp_path):
    def fail(p):
        raise RuntimeError("boom")

    with pytest.raises(RuntimeError, match="boom"):
        fabsim.run(fountain(frames=5), tmp_path, progress=fail)
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["status"] == "aborted" and summary["frames_written"] == 0
    # The reason names the exception (it said "a second request (Ctrl-C)", which never came).
    assert "the progress callback raising RuntimeError: boom" in summary["reason"], summary["reason"]


def test_write_frame_writes_one_frame_s_files(tmp_path):
    sim = fabsim.Simulation(fountain(frames=1))
    sim.advance_frame()
    sim.write_frame(tmp_path)
    assert (tmp_path / "particles" / "particles.0001.vdb").is_file()
    assert (tmp_path / "fabs" / "fabs.0001.vdb").is_file()


def test_threads_can_be_limited():
    fabsim.set_threads(1)
    try:
        assert fabsim.threads() == 1
    finally:
        fabsim.set_threads(None)
    assert fabsim.threads() >= 1
    # The CLI's bound: 2**31 - 1 threads hung creating them; 2**40 read back as 0.
    for count in (0, 1025, 2**31 - 1, 2**40):
        with pytest.raises(fabsim.InputError, match="give 1 to 1024"):
            fabsim.set_threads(count)
    assert fabsim.threads() >= 1
    # Not an int: named as such (it read "9223372036854775807 is not a thread count").
    for count in ("4", 2.0, True):
        with pytest.raises(fabsim.InputError, match="give an int from 1 to 1024"):
            fabsim.set_threads(count)
    assert fabsim.threads() >= 1


def test_a_dict_that_holds_itself_raises_input_error():
    # It recursed until the stack ran out (a segfault), as did 20,000 nested dicts.
    looped = copy.deepcopy(FOUNTAIN)
    looped["me"] = looped
    with pytest.raises(fabsim.InputError, match="nests more than 64 levels"):
        fabsim.Scene.from_dict(looped)
    deep = copy.deepcopy(FOUNTAIN)
    level = deep["description"] = {}
    for _ in range(20000):
        level["a"] = {}
        level = level["a"]
    with pytest.raises(fabsim.InputError, match="nests more than 64 levels"):
        fabsim.Scene.from_dict(deep)
    big = copy.deepcopy(FOUNTAIN)
    big["domain"] = {"min": [0, 0, 0], "max": [1, 1, 1], "resolution": 2**100}
    with pytest.raises(fabsim.InputError, match="beyond a 64-bit integer") as e:
        fabsim.Scene.from_dict(big)
    assert e.value.json_path == "domain.resolution"


def test_a_simulation_stepped_twice_at_once_is_refused():
    # A progress callback that steps its own simulation (and, the same way, a second thread)
    # is refused; it corrupted the particles (double free) from several threads.
    sim = fabsim.Simulation(fountain(frames=2))

    def step_again(fraction, substep):
        sim.advance_frame()

    with pytest.raises(fabsim.InputError, match="being stepped or written by another call"):
        sim.advance_frame(progress=step_again)
    sim.advance_frame()  # the lock is released after the refusal
    assert sim.frame >= 1


def test_arguments_past_the_cli_s_bounds_raise_input_error(tmp_path):
    sim = fabsim.Simulation(fountain(frames=1))
    sim.advance_frame()  # the nozzle has emitted
    outside = sim.positions().copy()
    outside[0, 0] += 5.0
    with pytest.raises(fabsim.InputError, match="lies outside the domain"):
        sim.set_positions(outside)
    with pytest.raises(fabsim.InputError, match="frame: -1 is not a frame number"):
        sim.write_frame(tmp_path, frame=-1)
    with pytest.raises(fabsim.InputError, match="out_dir: is empty"):
        sim.write_frame("")
    with pytest.raises(fabsim.InputError, match="frames: 10000000 is not a frame count"):
        fabsim.run(fountain(frames=1), tmp_path / "run", frames=10**7)
    assert not (tmp_path / "run").exists()
    # A run's folder: its frame 0 is not replaced by another state without overwrite=True.
    fabsim.run(fountain(frames=1), tmp_path / "run")
    before = (tmp_path / "run" / "particles" / "particles.0000.vdb").read_bytes()
    with pytest.raises(fabsim.InputError, match="holds a run's outputs"):
        sim.write_frame(tmp_path / "run", frame=0)
    assert (tmp_path / "run" / "particles" / "particles.0000.vdb").read_bytes() == before
    sim.write_frame(tmp_path / "run", frame=0, overwrite=True)
    assert (tmp_path / "run" / "particles" / "particles.0000.vdb").read_bytes() != before
