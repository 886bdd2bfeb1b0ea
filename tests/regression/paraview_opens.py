"""ParaView reads a wetsep series as written: run with pvbatch by tests/regression/paraview_opens.sh
and scripts/paraview_check. Checks that ParaView reports the time values the .pvd lists (every
one, to 1e-9 s), that the parts load with points, that their blocks carry the parts' names (solids,
fluid, wall_<name>: what the Pipeline Browser and the Multiblock Inspector show), and that the
point arrays are there; exits non-zero otherwise.
    pvbatch paraview_opens.py RUN.pvd [ARRAY ...]   (arrays beyond the solids' standard ones)"""
import sys
import xml.etree.ElementTree as ET

from paraview import servermanager
from paraview.simple import PVDReader
from vtkmodules.vtkCommonDataModel import vtkCompositeDataSet

pvd, extra = sys.argv[1], set(sys.argv[2:])
entries = list(ET.parse(pvd).getroot().iter("DataSet"))
listed = sorted({float(d.get("timestep")) for d in entries})
parts = sorted({d.get("name") for d in entries})
reader = PVDReader(FileName=pvd)
reader.UpdatePipelineInformation()
times = list(reader.TimestepValues)
reader.UpdatePipeline(times[-1])
info = reader.GetDataInformation()
arrays = set(reader.PointData.keys())
print(f"paraview: {pvd}: {len(times)} time steps ({times[0]} .. {times[-1]} s; the .pvd lists "
      f"{len(listed)}), {info.GetNumberOfPoints()} points, arrays {sorted(arrays)}")
need = {"velocity", "angular_velocity", "radius", "density", "force", "class", "contacts"} | extra
ok = True
if len(times) != len(listed) or any(abs(a - b) > 1e-9 for a, b in zip(times, listed)):
    print("paraview: the time values differ from the .pvd's")
    ok = False
if not need <= arrays:
    print(f"paraview: missing arrays {sorted(need - arrays)}")
    ok = False
data = servermanager.Fetch(reader)
blocks = sorted(data.GetMetaData(i).Get(vtkCompositeDataSet.NAME())
                for i in range(data.GetNumberOfBlocks())) if data.IsA("vtkMultiBlockDataSet") else []
print(f"paraview: blocks {blocks}")
if None in parts or blocks != parts:
    print(f"paraview: the blocks are not named after the parts {parts}")
    ok = False
if info.GetNumberOfPoints() == 0:
    print("paraview: no points")
    ok = False
sys.exit(0 if ok else 1)
