"""Tests of bench/fe_reference, the finite-element reference of docs/refinement.md ("An independent
reference"): with smooth plates it must give the element test, between rough plates the documented
reference before the peak, and a malformed command line is one line and exit 2.
Usage: python3 test_fe_reference.py FE_REFERENCE MFSOIL [unittest arguments]"""
import csv
import os
import subprocess
import sys
import tempfile
import unittest

FE, MFSOIL = sys.argv[1], sys.argv[2]


def curve(path, x, y):
    with open(path, newline="") as f:
        return [(float(r[x]), float(r[y])) for r in csv.DictReader(f)]


def at(points, x):
    """y at x, linear between the two rows around it."""
    for (x0, y0), (x1, y1) in zip(points, points[1:]):
        if x0 <= x <= x1 + 1e-9:  # the last row ends at the target up to rounding
            return y0 + (y1 - y0) * min(1.0, (x - x0) / (x1 - x0))
    raise AssertionError(f"eps1 = {x} not in the curve")


class FeReference(unittest.TestCase):
    def setUp(self):
        self.dir = tempfile.TemporaryDirectory()

    def tearDown(self):
        self.dir.cleanup()

    def fe(self, name, *args):
        out = os.path.join(self.dir.name, name + ".csv")
        run = subprocess.run([FE, *args, "--out", out], capture_output=True, text=True, timeout=600)
        self.assertEqual(run.returncode, 0, run.stderr)
        return curve(out, "eps1", "q")

    def test_smooth_plates_give_the_element_test(self):
        # A homogeneous sample: only the time integration differs (the FE's explicit Euler step of 2e-4
        # against the element test's adaptive one): measured 0.46 % at 0.02 and 0.18 % at 0.04, the
        # step's first-order error falling as the curve flattens.
        fe = self.fe("smooth", "--nr", "4", "--nz", "8", "--plates", "smooth", "--eps1-max", "0.04")
        element = os.path.join(self.dir.name, "element.csv")
        run = subprocess.run([MFSOIL, "element", "triaxial", "--e0", "0.67", "--eps1-max", "0.04", "--out", element],
                             capture_output=True, text=True, timeout=600)
        self.assertEqual(run.returncode, 0, run.stderr)
        reference = curve(element, "eps1", "q")
        for eps1, bar in ((0.02, 0.01), (0.04, 0.005)):
            self.assertLess(abs(at(fe, eps1) / at(reference, eps1) - 1), bar, eps1)

    def test_rough_plates_give_the_documented_reference_before_the_peak(self):
        # B-bar, 4 x 8 and 8 x 16 elements: q(0.02) 418.6 and 417.8 kPa, the finest mesh of the study
        # (64 x 128) 416.6: the two within 0.5 % of each other and of it (the study's changes fall at
        # an order of about 1/2, the rims' singularity).
        coarse = at(self.fe("coarse", "--nr", "4", "--nz", "8", "--bbar", "--eps1-max", "0.02"), 0.02)
        fine = at(self.fe("fine", "--nr", "8", "--nz", "16", "--bbar", "--eps1-max", "0.02"), 0.02)
        self.assertLess(abs(fine / coarse - 1), 0.005)
        self.assertLess(abs(fine / 416.6 - 1), 0.005)
        self.assertGreater(coarse, fine)  # from above, as documented

    def test_a_malformed_command_line_is_one_line_and_exit_2(self):
        run = subprocess.run([FE, "--nr", "0"], capture_output=True, text=True, timeout=60)
        self.assertEqual(run.returncode, 2)
        self.assertIn("--nr '0'", run.stderr.splitlines()[0])

    def test_a_law_it_does_not_know_or_a_parameter_out_of_range_is_exit_2(self):
        for args, said in ((["--law", "nope"], "unknown material 'nope'"),
                           (["--law", "linear-elastic", "--nu", "0.7"], "nu = 0.7"),
                           (["--E", "5e4"], "'E'")):
            run = subprocess.run([FE, *args], capture_output=True, text=True, timeout=60)
            self.assertEqual(run.returncode, 2, args)
            self.assertIn(said, run.stderr.splitlines()[0], args)


if __name__ == "__main__":
    unittest.main(argv=[sys.argv[0], *sys.argv[3:]])
