"""Regenerate example_data/small_oscillation.csv (run from the project root)."""
import afm_ehd as ae
s = ae.Scene(ae.Sphere(10e-6), ae.Fluid(0.1), ae.ElasticLayer(1e6, 0.45, 1e-6), ae.Oscillation(20e-9, 0.2e-9, 1e3, cycles=10))
r = ae.simulate(s, samples=64)
df = r.to_dataframe()[["time", "apex_height", "force"]]
df.to_csv("example_data/small_oscillation.csv", index=False, float_format="%.17g")
print(len(df))
