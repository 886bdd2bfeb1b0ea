// The only translation unit that includes OpenCASCADE: STEP and IGES files are read as B-rep
// solids, tessellated by BRepMesh to the case's tolerance, and returned as triangle meshes in
// metres (the file's own length unit is honoured). It also builds the drum with lifters that
// `wetsep make-drum` writes.
#include <BRepAlgoAPI_Cut.hxx>
#include <BRepBndLib.hxx>
#include <BRepBuilderAPI_Transform.hxx>
#include <BRepMesh_IncrementalMesh.hxx>
#include <BRepPrimAPI_MakeBox.hxx>
#include <BRepPrimAPI_MakeCylinder.hxx>
#include <BRep_Builder.hxx>
#include <BRep_Tool.hxx>
#include <Bnd_Box.hxx>
#include <IGESControl_Controller.hxx>
#include <IGESControl_Reader.hxx>
#include <IGESControl_Writer.hxx>
#include <Interface_Static.hxx>
#include <Message.hxx>
#include <Message_Messenger.hxx>
#include <Poly_Triangulation.hxx>
#include <STEPControl_Controller.hxx>
#include <STEPControl_Reader.hxx>
#include <STEPControl_Writer.hxx>
#include <Standard_Failure.hxx>
#include <TopExp_Explorer.hxx>
#include <TopLoc_Location.hxx>
#include <TopoDS.hxx>
#include <TopoDS_Compound.hxx>
#include <TopoDS_Face.hxx>
#include <TopoDS_Shape.hxx>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <gp_Ax2.hxx>
#include <gp_Trsf.hxx>
#include <mutex>

#include "wetsep/core/error.hpp"
#include "wetsep/geometry/import/mesh_files.hpp"

namespace wetsep {

namespace {

// OpenCASCADE keeps its exchange settings in process-wide statics.
std::mutex& cad_mutex() {
  static std::mutex m;
  return m;
}

void quiet_messages() {
  static bool done = false;
  if (done) return;
  // The readers print their own progress and warnings to stdout; the run log is ours.
  Message::DefaultMessenger()->RemovePrinters(STANDARD_TYPE(Message_Printer));
  done = true;
}

// Triangles of every face of `shape`, in the shape's (metre) coordinates, outward normals of a
// solid (faces flipped by their orientation).
TriMesh triangulate(const TopoDS_Shape& shape, const std::string& name) {
  TriMesh mesh;
  mesh.name = name;
  for (TopExp_Explorer ex(shape, TopAbs_FACE); ex.More(); ex.Next()) {
    const TopoDS_Face& face = TopoDS::Face(ex.Current());
    TopLoc_Location loc;
    const Handle(Poly_Triangulation) tri = BRep_Tool::Triangulation(face, loc);
    if (tri.IsNull()) continue;
    const gp_Trsf trsf = loc.Transformation();
    const int offset = static_cast<int>(mesh.vertices.size());
    for (int k = 1; k <= tri->NbNodes(); ++k) {
      const gp_Pnt p = tri->Node(k).Transformed(trsf);
      mesh.vertices.emplace_back(p.X(), p.Y(), p.Z());
    }
    const bool reversed = face.Orientation() == TopAbs_REVERSED;
    for (int k = 1; k <= tri->NbTriangles(); ++k) {
      int a, b, c;
      tri->Triangle(k).Get(a, b, c);
      if (reversed) std::swap(b, c);
      mesh.triangles.push_back({offset + a - 1, offset + b - 1, offset + c - 1});
    }
  }
  return mesh;
}

double shape_size(const TopoDS_Shape& shape) {
  Bnd_Box box;
  BRepBndLib::Add(shape, box);
  if (box.IsVoid()) return 0.0;
  return std::sqrt(box.SquareExtent());
}

}  // namespace

std::vector<TriMesh> read_cad_file(const std::string& path, const MeshReadOptions& options) {
  std::lock_guard<std::mutex> lock(cad_mutex());
  quiet_messages();
  const std::string ext = lower_extension(path);
  const bool step = ext == ".step" || ext == ".stp";
  TopoDS_Shape shape;
  try {
    if (step) {
      STEPControl_Controller::Init();
      // Convert every length to metres whatever unit the file declares.
      Interface_Static::SetCVal("xstep.cascade.unit", "M");
      STEPControl_Reader reader;
      if (reader.ReadFile(path.c_str()) != IFSelect_RetDone)
        throw InputError(path, 0, 0, "", "cannot read STEP file (not a valid ISO 10303-21 file)");
      if (reader.TransferRoots() == 0)
        throw InputError(path, 0, 0, "", "the STEP file holds no shape that can be transferred");
      shape = reader.OneShape();
    } else {
      IGESControl_Controller::Init();
      Interface_Static::SetCVal("xstep.cascade.unit", "M");
      IGESControl_Reader reader;
      if (reader.ReadFile(path.c_str()) != IFSelect_RetDone)
        throw InputError(path, 0, 0, "", "cannot read IGES file");
      if (reader.TransferRoots() == 0)
        throw InputError(path, 0, 0, "", "the IGES file holds no shape that can be transferred");
      shape = reader.OneShape();
    }
  } catch (const Standard_Failure& f) {
    throw InputError(path, 0, 0, "",
                     std::string("OpenCASCADE failed to read it: ") + f.GetMessageString());
  }
  if (shape.IsNull()) throw InputError(path, 0, 0, "", "the file holds no shape");
  const double size = shape_size(shape);
  if (!(size > 0.0)) throw InputError(path, 0, 0, "", "the file's shape is empty");
  const double deflection = options.tolerance > 0.0 ? options.tolerance : 1e-3 * size;
  try {
    BRepMesh_IncrementalMesh mesher(shape, deflection, false, options.angular_tolerance, false);
    if (!mesher.IsDone()) throw InputError(path, 0, 0, "", "the tessellation failed");
  } catch (const Standard_Failure& f) {
    throw InputError(path, 0, 0, "",
                     std::string("the tessellation failed: ") + f.GetMessageString());
  }
  // One wall part per solid (or per shell / the whole shape when there are no solids).
  const std::string stem = std::filesystem::path(path).stem().string();
  std::vector<TriMesh> parts;
  for (TopAbs_ShapeEnum kind : {TopAbs_SOLID, TopAbs_SHELL}) {
    int n = 0;
    for (TopExp_Explorer ex(shape, kind); ex.More(); ex.Next()) ++n;
    if (n == 0) continue;
    int k = 0;
    for (TopExp_Explorer ex(shape, kind); ex.More(); ex.Next()) {
      ++k;
      TriMesh m = triangulate(ex.Current(), n == 1 ? stem : stem + "_" + std::to_string(k));
      if (!m.triangles.empty()) parts.push_back(std::move(m));
    }
    break;
  }
  if (parts.empty()) {
    TriMesh m = triangulate(shape, stem);
    if (!m.triangles.empty()) parts.push_back(std::move(m));
  }
  if (parts.empty()) throw InputError(path, 0, 0, "", "the file holds no faces to tessellate");
  for (auto& m : parts) {
    const Box b = m.bounds();
    weld_vertices(m, 1e-9 * (b.max - b.min).norm());
  }
  return parts;
}

// The drum's water domain: a cylinder about the y axis (centred at the origin, y from -depth/2 to
// depth/2) with `lifters` rectangular bars cut out of it along the wall, evenly spaced, the first
// at the bottom (angle measured about +y from -z).
TriMesh make_drum(const DrumSpec& d, const std::string& step_path, const std::string& iges_path) {
  std::lock_guard<std::mutex> lock(cad_mutex());
  quiet_messages();
  if (!(d.diameter > 0.0 && d.depth > 0.0 && d.lifter_height >= 0.0 && d.lifter_width >= 0.0 &&
        d.lifters >= 0 && d.lifter_height < 0.5 * d.diameter))
    throw Error("make_drum: invalid drum dimensions");
  const double r = 0.5 * d.diameter;
  // Cylinder along +y from y = -depth/2.
  const gp_Ax2 axis(gp_Pnt(0.0, -0.5 * d.depth, 0.0), gp_Dir(0.0, 1.0, 0.0));
  TopoDS_Shape drum = BRepPrimAPI_MakeCylinder(axis, r, d.depth).Shape();
  // (separate_lifters: the shell and the bars as solids of their own, crossing, in a compound.)
  TopoDS_Compound assembly;
  BRep_Builder builder;
  if (d.separate_lifters) {
    builder.MakeCompound(assembly);
    builder.Add(assembly, drum);
  }
  for (int k = 0; k < d.lifters && d.lifter_height > 0.0; ++k) {
    // A bar from radius r - h to beyond the wall, full depth, width w, at the bottom; rotated.
    const double over = 0.1 * r;
    TopoDS_Shape bar =
        BRepPrimAPI_MakeBox(gp_Pnt(-0.5 * d.lifter_width, -d.depth, -(r + over)),
                            gp_Pnt(0.5 * d.lifter_width, d.depth, -(r - d.lifter_height)))
            .Shape();
    gp_Trsf rot;
    rot.SetRotation(gp_Ax1(gp_Pnt(0, 0, 0), gp_Dir(0, 1, 0)), 2.0 * M_PI * k / d.lifters);
    bar = BRepBuilderAPI_Transform(bar, rot, true).Shape();
    if (d.separate_lifters) {
      builder.Add(assembly, bar);
      continue;
    }
    BRepAlgoAPI_Cut cut(drum, bar);
    if (!cut.IsDone())
      throw Error("make_drum: the boolean cut of lifter " + std::to_string(k) + " failed");
    drum = cut.Shape();
  }
  if (d.separate_lifters) drum = assembly;
  if (!step_path.empty()) {
    STEPControl_Controller::Init();
    // Written in millimetres, as CAD systems usually do; readers convert with the file's unit.
    Interface_Static::SetCVal("xstep.cascade.unit", "M");
    Interface_Static::SetCVal("write.step.unit", "MM");
    STEPControl_Writer w;
    if (w.Transfer(drum, STEPControl_AsIs) != IFSelect_RetDone ||
        w.Write(step_path.c_str()) != IFSelect_RetDone)
      throw Error("cannot write STEP file " + step_path);
  }
  if (!iges_path.empty()) {
    IGESControl_Controller::Init();
    Interface_Static::SetCVal("xstep.cascade.unit", "M");
    // The IGES writer takes the shape's numbers as being in the file's unit: scale to mm.
    gp_Trsf mm;
    mm.SetScale(gp_Pnt(0, 0, 0), 1000.0);
    IGESControl_Writer w("MM", 1);
    w.AddShape(BRepBuilderAPI_Transform(drum, mm, true).Shape());
    w.ComputeModel();
    if (!w.Write(iges_path.c_str())) throw Error("cannot write IGES file " + iges_path);
  }
  BRepMesh_IncrementalMesh mesher(drum, d.tolerance, false, 0.35, false);
  TriMesh mesh = triangulate(drum, "drum");
  const Box b = mesh.bounds();
  weld_vertices(mesh, 1e-9 * (b.max - b.min).norm());
  return mesh;
}

}  // namespace wetsep
