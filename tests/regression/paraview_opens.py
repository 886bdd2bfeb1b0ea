"""ParaView reads a wetsep series as written: run by tests/regression/paraview_opens.sh with
pvbatch. Checks the time steps, the parts and the point arrays, and exits non-zero otherwise."""
import sys

from paraview.simple import PVDReader

pvd, expected_frames = sys.argv[1], int(sys.argv[2])
reader = PVDReader(FileName=pvd)
reader.UpdatePipelineInformation()
times = list(reader.TimestepValues)
reader.UpdatePipeline(times[-1])
info = reader.GetDataInformation()
arrays = set(reader.PointData.keys())
print(f"paraview: {pvd}: {len(times)} time steps ({times[0]} .. {times[-1]} s), "
      f"{info.GetNumberOfPoints()} points, arrays {sorted(arrays)}")
need = {"velocity", "angular_velocity", "radius", "density", "force", "class", "contacts"}
ok = len(times) == expected_frames and need <= arrays and info.GetNumberOfPoints() > 0
sys.exit(0 if ok else 1)
