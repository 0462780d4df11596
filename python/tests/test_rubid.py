"""The rubid Python module against physics and against the files it writes, read with h5py and
json alone. Run by ctest (Python.Module) with PYTHONPATH at the built module."""
import json
import math
import os
import tempfile
import unittest

import h5py
import numpy as np

import rubid

SOURCE = os.environ.get("RUBID_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))
STORE = os.path.join(SOURCE, "measurements", "rk4_synthetic_d0.5mm.h5")

# Table 1 of the paper (the model's defaults).
M, C, K, E = 1.25, 8.5, 35000.0, 36e-6


def jeffcott_pp_m(rpm, m=M, c=C, k=K, e=E):
    """pk-pk of the linear unbalance response m e w^2 / |k - m w^2 + i c w|, twice the amplitude."""
    w = rpm * 2 * math.pi / 60
    return 2 * m * e * w * w / math.hypot(k - m * w * w, c * w)


class Simulate(unittest.TestCase):
    def test_below_contact_is_the_jeffcott_steady_state(self):
        r = rubid.simulate(1000.0, revs=12, params={"d": "0.5mm"})
        self.assertEqual(r["x_m"].shape, (12, 128))
        want = jeffcott_pp_m(1000.0)
        self.assertAlmostEqual(r["pp_x_um"] * 1e-6 / want, 1.0, places=4)
        self.assertAlmostEqual(r["pp_y_um"] * 1e-6 / want, 1.0, places=4)
        # The samples themselves: a circle of that diameter.
        radius = np.hypot(r["x_m"], r["y_m"])
        self.assertLess(np.max(np.abs(radius / (want / 2) - 1)), 1e-4)

    def test_parameters_take_units_and_other_values(self):
        r = rubid.simulate(1200.0, revs=6, params={"e": "50um", "k": "40N/mm", "d": 1e-3})
        self.assertAlmostEqual(r["pp_x_um"] * 1e-6 / jeffcott_pp_m(1200.0, e=50e-6, k=40000.0), 1.0, places=4)

    def test_errors_are_rubid_errors_with_the_library_message(self):
        with self.assertRaises(rubid.Error) as cm:
            rubid.simulate(1000.0, params={"e": "3 parsecs"})
        self.assertIn("e", str(cm.exception))
        self.assertIn("3 parsecs", str(cm.exception))
        with self.assertRaises(rubid.Error) as cm:
            rubid.simulate(1000.0, params={"q": 1.0})
        self.assertIn("parameter 'q': not a model parameter", str(cm.exception))
        self.assertTrue(issubclass(rubid.Error, RuntimeError))


class Sweep(unittest.TestCase):
    def test_stepped_sweep_follows_jeffcott_until_the_stop(self):
        s = rubid.sweep(1000, 1600, 300, settle_revs=100, measure_revs=12, samples_per_rev=64)
        np.testing.assert_allclose(s["speed_rpm"], [1000, 1300, 1600])
        # Below contact (0.1 mm clearance: 1000 rpm) the linear response; at the critical speed
        # the stop holds pk-pk y far below the linear 1.8 mm.
        self.assertAlmostEqual(s["pp_x_um"][0] * 1e-6 / jeffcott_pp_m(1000), 1.0, places=4)
        self.assertGreater(jeffcott_pp_m(1600) * 1e6, 1500)
        self.assertLess(s["pp_y_um"][2], 400)
        self.assertEqual(s["n_revs"][0], 12)
        r = rubid.sweep(1000, 1600, 300, settle_revs=100, measure_revs=12, samples_per_rev=64, records=True)
        self.assertEqual(r["x_m"].shape, (3, 12, 64))
        np.testing.assert_allclose(np.ptp(r["y_m"].reshape(3, -1), axis=1) * 1e6, s["pp_y_um"], rtol=0.01)


class StoreAndFiles(unittest.TestCase):
    def test_store_matches_h5py(self):
        st = rubid.Store(STORE)
        self.assertEqual(len(st), 2)
        self.assertIn("d0.5mm_up", st.names)
        sw = st["d0.5mm_up"]
        with h5py.File(STORE, "r") as f:
            # docs/measurement-format.md, "Layout"
            self.assertEqual(f.attrs["format"], "rubid-measurements")
            self.assertEqual(f.attrs["format_version"], 1)
            g = f["sweeps/d0.5mm_up"]
            self.assertEqual(g.attrs["clearance_m"], sw.info["clearance_m"])
            self.assertEqual(g.attrs["direction"], sw.info["direction"])
            self.assertEqual(g.attrs["synthetic"], 1)
            self.assertTrue(sw.info["synthetic"])
            self.assertEqual(g["reduced"].attrs["rows"], len(sw.reduced["speed_rpm"]))
            for col in ("speed_rpm", "pp_x_um", "pp_y_um", "phase_1x_x_deg", "n_revs"):
                np.testing.assert_array_equal(g["reduced"][col][:], sw.reduced[col])
                self.assertTrue(g["reduced"][col].attrs["unit"])
            self.assertEqual(g["reduced/pp_y_um"].attrs["unit"], "um")
            np.testing.assert_array_equal(g["revolutions/start_s"][:], sw.revolution_start_s)
            spec = sw.full_spectrum  # absent in stores written before it (the bundled ones)
            self.assertEqual(spec is None, "full_spectrum" not in g)
            if spec is not None:
                np.testing.assert_array_equal(
                    g["full_spectrum/amp_pp_um"][:].reshape(spec["amp_pp_um"].shape), spec["amp_pp_um"])
            self.assertAlmostEqual(g["synthesis"].attrs["e_m"], sw.info["synthesis"]["e_m"])

    def test_import_csv_of_a_circular_orbit(self):
        # 3 s at 1200 rpm, 4096 Hz: a 50 um circle (zero-pk) and a 10 V keyphasor with a notch
        # 3 % of a revolution wide at each mark; one bin, pk-pk and 1X 100 um.
        t = np.arange(0, 3.0, 1 / 4096)
        theta = 2 * np.pi * 20.0 * t
        frac = (theta / (2 * np.pi)) % 1.0
        kp = np.where(frac < 0.03, 0.0, 10.0)
        d = tempfile.mkdtemp(prefix="rubid-py-")
        csv = os.path.join(d, "circle.csv")
        np.savetxt(csv, np.column_stack([t, 50 * np.cos(theta), 50 * np.sin(theta), kp]),
                   delimiter=",", header="time_s,x_um,y_um,keyphasor_V", comments="", fmt="%.6f")
        sw = rubid.import_csv(csv, "0.5mm", output=os.path.join(d, "c.h5"))
        self.assertEqual(sw.name, "circle")
        red = rubid.Store(os.path.join(d, "c.h5"))["circle"].reduced
        self.assertEqual(len(red["speed_rpm"]), 1)
        self.assertAlmostEqual(red["speed_rpm"][0], 1200.0, delta=0.1)
        self.assertAlmostEqual(red["pp_x_um"][0], 100.0, delta=0.1)
        self.assertAlmostEqual(red["amp_1x_y_um"][0], 100.0, delta=0.1)
        with self.assertRaises(rubid.Error) as cm:
            rubid.import_csv(csv, "0.5mm", format="system1")
        self.assertIn(csv + ":1: not a System 1 / ADRE export", str(cm.exception))

    def test_missing_store_is_an_error(self):
        with self.assertRaises(rubid.Error) as cm:
            rubid.Store("/nonexistent/none.h5")
        self.assertIn("/nonexistent/none.h5", str(cm.exception))


class Fit(unittest.TestCase):
    def test_fit_recovers_e_and_result_json_reads_with_json(self):
        with h5py.File(STORE, "r") as f:
            truth = dict(f["sweeps/d0.5mm_up/synthesis"].attrs)
        e_true = float(truth["e_m"])
        # Below contact at 0.5 mm (1350-1500 rpm): e free from 30 % off; the dead band and the
        # heavy-spot angle fixed at the store's generating values.
        config = {
            "data": [STORE], "sweeps": ["d0.5mm_up"], "laws": ["piecewise"], "free": ["e"],
            "starts": 1, "threads": 2,
            "parameters": {"e": {"value": "25um"}, "db": {"value": float(truth["db_m"])},
                           "beta": {"value": float(truth["beta_rad"])}},
            "bins": {"speed_range": "1350:1500"},
            "uncertainty": {"profile": []},
        }
        out = tempfile.mkdtemp(prefix="rubid-py-")
        result = rubid.fit(config, output=out)
        model = result["models"][0]
        self.assertEqual(model["law"], "piecewise")
        self.assertTrue(model["fitted"])
        e = model["parameters"]["e"]
        self.assertAlmostEqual(e["value"] / e_true, 1.0, delta=0.02)
        self.assertLessEqual(e["ci95"][0], e_true)
        self.assertGreaterEqual(e["ci95"][1], e_true)
        # docs/result-schema.md, with json alone
        with open(os.path.join(out, "result.json")) as f:
            on_disk = json.load(f)
        self.assertEqual(on_disk["format"], "rubid-fit-result")
        self.assertEqual(on_disk["format_version"], 1)
        self.assertEqual(on_disk["models"][0]["parameters"]["e"]["value"], e["value"])
        self.assertEqual(on_disk["models"][0]["parameters"]["e"]["unit"], "m")
        sweep = on_disk["sweeps"][0]
        self.assertEqual(sweep["name"], "d0.5mm_up")
        st = rubid.Store(STORE)["d0.5mm_up"]
        self.assertEqual(sweep["clearance_m"], st.info["clearance_m"])
        # The fitted bins are those in the speed range, the others left out with their reason.
        speeds = np.array(sweep["measured"]["speed_rpm"])
        self.assertTrue(np.all((speeds >= 1350) & (speeds <= 1500)))
        left_out = [b["speed_rpm"] for b in sweep["bin_selection"]["left_out"]]
        self.assertTrue(all(s < 1350 or s > 1500 for s in left_out))
        self.assertEqual(len(left_out) + len(speeds), len(st.reduced["speed_rpm"]))
        self.assertTrue(os.path.exists(os.path.join(out, "fit.h5")))

    def test_toml_text_and_file_give_the_config_file_messages(self):
        text = 'data = ["%s"]\nlaws = ["piecewise"]\nfree = ["e"]\n[parameters.e]\nvalue = "3 parsecs"\n' % STORE
        path = os.path.join(tempfile.mkdtemp(prefix="rubid-py-"), "bad.toml")
        with open(path, "w") as f:
            f.write(text)
        with self.assertRaises(rubid.Error) as from_text:
            rubid.fit(text)
        with self.assertRaises(rubid.Error) as from_file:
            rubid.fit(path)
        self.assertIn("3 parsecs", str(from_text.exception))
        self.assertIn(path, str(from_file.exception))
        # The same reason after the name of the source.
        self.assertEqual(str(from_text.exception).split("3 parsecs", 1)[1],
                         str(from_file.exception).split("3 parsecs", 1)[1])

    def test_fit_refuses_a_bad_config_with_its_message(self):
        with self.assertRaises(rubid.Error) as cm:
            rubid.fit({"data": [STORE], "laws": ["elastic"]})
        self.assertIn("elastic", str(cm.exception))


if __name__ == "__main__":
    unittest.main()
