// VTK output layer: .vtp parts written with vtkXMLPolyDataWriter (appended, raw, optional
// compression) and a .pvd collection rewritten atomically. The only translation unit (with
// render/) that includes VTK headers.
#include "wetsep/io/vtk_series.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <set>
#include <string>
#include <system_error>
#include <utility>
#include <vector>

#include <vtkCellArray.h>
#include <vtkCellData.h>
#include <vtkCommand.h>
#include <vtkDataArray.h>
#include <vtkDoubleArray.h>
#include <vtkExecutive.h>
#include <vtkFieldData.h>
#include <vtkIdTypeArray.h>
#include <vtkIntArray.h>
#include <vtkLZ4DataCompressor.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkSmartPointer.h>
#include <vtkStringArray.h>
#include <vtkXMLDataElement.h>
#include <vtkXMLDataParser.h>
#include <vtkXMLPolyDataReader.h>
#include <vtkXMLPolyDataWriter.h>
#include <vtkZLibDataCompressor.h>

#include "wetsep/core/error.hpp"

namespace wetsep::io {

namespace fs = std::filesystem;

namespace {

// Collects VTK error and warning messages of the objects it observes, so that failures become
// exceptions with the text VTK would otherwise print to its output window.
class MessageCollector : public vtkCommand {
 public:
  static MessageCollector* New() { return new MessageCollector; }
  vtkTypeMacro(MessageCollector, vtkCommand);

  void Execute(vtkObject* /*caller*/, unsigned long event, void* call_data) override {
    const char* text = static_cast<const char*>(call_data);
    std::string msg = text ? text : "(no message)";
    // "ERROR: In <source>, line N\n<Class> (0x...): <message>\n<details>": keep <message>.
    if (msg.rfind("ERROR: In ", 0) == 0 || msg.rfind("Warning: In ", 0) == 0) {
      const size_t nl = msg.find('\n');
      msg = nl == std::string::npos ? std::string() : msg.substr(nl + 1);
    }
    if (const size_t p = msg.find(" (0x"); p != std::string::npos) {
      const size_t q = msg.find("): ", p);
      if (q != std::string::npos && msg.find_first_of(" \n") == p) msg = msg.substr(q + 3);
    }
    if (const size_t nl = msg.find('\n'); nl != std::string::npos) msg.resize(nl);
    while (!msg.empty() && (msg.back() == '\r' || msg.back() == ' ' || msg.back() == '.')) {
      msg.pop_back();
    }
    if (event == vtkCommand::ErrorEvent) {
      ++errors_;
      if (!errors_text_.empty()) errors_text_ += "; ";
      errors_text_ += msg;
    }
    // Warnings are swallowed: they would only clutter stderr; failures are judged by errors and
    // return codes.
  }

  bool has_errors() const { return errors_ > 0; }
  std::string text() const { return errors_text_; }

 private:
  int errors_ = 0;
  std::string errors_text_;
};

void observe(vtkObject* object, MessageCollector* collector) {
  if (!object) return;
  object->AddObserver(vtkCommand::ErrorEvent, collector);
  object->AddObserver(vtkCommand::WarningEvent, collector);
}

// Appends what VTK said; the executive's generic "returned failure" only when nothing else.
std::string with_vtk_messages(std::string what, const MessageCollector& collector,
                              const MessageCollector* fallback = nullptr) {
  if (collector.has_errors()) {
    what += " (VTK: " + collector.text() + ")";
  } else if (fallback && fallback->has_errors()) {
    what += " (VTK: " + fallback->text() + ")";
  }
  return what;
}

// A part name becomes a folder and a file prefix: keep it to one plain path component.
void check_part_name(const std::string& part) {
  if (part.empty() || part == "." || part == ".." ||
      part.find_first_of("/\\") != std::string::npos || part.find('\0') != std::string::npos) {
    throw Error("VTK output: invalid part name '" + part +
                "' (it must be a non-empty name without '/' or '\\', not '.' or '..')");
  }
}

std::string frame_file(const std::string& part, int frame) {
  char digits[32];
  std::snprintf(digits, sizeof digits, "%06d", frame);
  return part + "/" + part + "_" + digits + ".vtp";
}

std::string xml_escape(const std::string& s) {
  std::string out;
  out.reserve(s.size());
  for (char c : s) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&apos;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

std::string format_time(double t) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.17g", t);
  return buf;
}

// A relative path that stays inside the output directory (safe to delete on restart).
bool is_contained_relative(const std::string& file) {
  if (file.empty()) return false;
  fs::path p(file);
  if (p.is_absolute() || p.has_root_name() || p.has_root_directory()) return false;
  for (const auto& component : p) {
    if (component == "..") return false;
  }
  return true;
}

// Removes a temporary file we created (never a directory of the same name).
void remove_temporary(const fs::path& tmp) {
  std::error_code ec;
  if (fs::is_regular_file(fs::symlink_status(tmp, ec))) fs::remove(tmp, ec);
}

// Writes `content` to `path` atomically: a temporary file in the same folder, flushed to disk,
// then renamed onto the final name.
void write_file_atomically(const fs::path& path, const std::string& content) {
  const fs::path tmp = path.string() + ".tmp";
  const std::string tmp_s = tmp.string();
  int fd = ::open(tmp_s.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) {
    throw Error("cannot write '" + path.string() + "': cannot create temporary file '" + tmp_s +
                "': " + std::strerror(errno));
  }
  const char* p = content.data();
  size_t left = content.size();
  while (left > 0) {
    ssize_t n = ::write(fd, p, left);
    if (n < 0) {
      if (errno == EINTR) continue;
      const int err = errno;
      ::close(fd);
      remove_temporary(tmp);
      throw Error("cannot write '" + path.string() + "': writing '" + tmp_s +
                  "' failed: " + std::strerror(err));
    }
    p += n;
    left -= static_cast<size_t>(n);
  }
  const int sync_rc = ::fsync(fd);
  const int sync_err = errno;
  const int close_rc = ::close(fd);
  if (sync_rc != 0 || close_rc != 0) {
    const int err = sync_rc != 0 ? sync_err : errno;
    remove_temporary(tmp);
    throw Error("cannot write '" + path.string() + "': flushing '" + tmp_s +
                "' failed: " + std::strerror(err));
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) {
    remove_temporary(tmp);
    throw Error("cannot write '" + path.string() + "': renaming '" + tmp_s +
                "' failed: " + ec.message());
  }
}

void create_directories(const fs::path& dir, const std::string& what) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir)) {
    throw Error("cannot create " + what + " directory '" + dir.string() +
                "': " + (ec ? ec.message() : std::string("not a directory")));
  }
}

void check_poly_data(const PolyData& data, const std::string& file) {
  auto fail = [&](const std::string& what) {
    throw Error("cannot write VTK file '" + file + "': " + what);
  };
  if (data.points.size() % 3 != 0) {
    fail("points has " + std::to_string(data.points.size()) +
         " values, not a multiple of 3 (x y z per point)");
  }
  const size_t n = data.points.size() / 3;
  if (n > static_cast<size_t>(VTK_ID_MAX)) fail("too many points");
  if (data.triangles.size() % 3 != 0) {
    fail("triangles has " + std::to_string(data.triangles.size()) +
         " indices, not a multiple of 3");
  }
  for (size_t i = 0; i < data.triangles.size(); ++i) {
    const int v = data.triangles[i];
    if (v < 0 || static_cast<size_t>(v) >= n) {
      fail("triangle " + std::to_string(i / 3) + " refers to point " + std::to_string(v) +
           " but there are " + std::to_string(n) + " points");
    }
  }
  std::set<std::string> names;
  auto check_array = [&](const std::string& kind, const std::string& name, int components,
                         size_t size) {
    if (name.empty()) fail(kind + " array with an empty name");
    if (!names.insert(name).second) fail("two point arrays are named '" + name + "'");
    if (components < 1) {
      fail(kind + " array '" + name + "' has " + std::to_string(components) + " components");
    }
    if (size != n * static_cast<size_t>(components)) {
      fail(kind + " array '" + name + "' has " + std::to_string(size) + " values, expected " +
           std::to_string(n) + " points x " + std::to_string(components) +
           " components = " + std::to_string(n * static_cast<size_t>(components)));
    }
  };
  for (const auto& a : data.point_arrays)
    check_array("point", a.name, a.components, a.values.size());
  for (const auto& a : data.int_arrays) check_array("int", a.name, a.components, a.values.size());
  std::set<std::string> field_names;
  for (const auto& f : data.field_strings) {
    if (f.first.empty()) fail("field string array with an empty name");
    if (!field_names.insert(f.first).second) fail("two field arrays are named '" + f.first + "'");
  }
}

vtkSmartPointer<vtkPolyData> to_vtk(const PolyData& data) {
  const vtkIdType n = static_cast<vtkIdType>(data.points.size() / 3);
  auto poly = vtkSmartPointer<vtkPolyData>::New();

  vtkNew<vtkDoubleArray> coords;
  coords->SetNumberOfComponents(3);
  coords->SetNumberOfTuples(n);
  std::copy(data.points.begin(), data.points.end(), coords->GetPointer(0));
  vtkNew<vtkPoints> points;
  points->SetDataTypeToDouble();
  points->SetData(coords);
  poly->SetPoints(points);

  vtkNew<vtkCellArray> cells;
  vtkNew<vtkIdTypeArray> offsets;
  vtkNew<vtkIdTypeArray> connectivity;
  if (data.triangles.empty()) {
    // One vtkVertex per point.
    offsets->SetNumberOfValues(n + 1);
    connectivity->SetNumberOfValues(n);
    for (vtkIdType i = 0; i < n; ++i) {
      offsets->SetValue(i, i);
      connectivity->SetValue(i, i);
    }
    offsets->SetValue(n, n);
    cells->SetData(offsets, connectivity);
    poly->SetVerts(cells);
  } else {
    const vtkIdType nt = static_cast<vtkIdType>(data.triangles.size() / 3);
    offsets->SetNumberOfValues(nt + 1);
    connectivity->SetNumberOfValues(3 * nt);
    for (vtkIdType t = 0; t <= nt; ++t) offsets->SetValue(t, 3 * t);
    for (vtkIdType i = 0; i < 3 * nt; ++i) connectivity->SetValue(i, data.triangles[i]);
    cells->SetData(offsets, connectivity);
    poly->SetPolys(cells);
  }

  for (const auto& a : data.point_arrays) {
    vtkNew<vtkDoubleArray> arr;
    arr->SetName(a.name.c_str());
    arr->SetNumberOfComponents(a.components);
    arr->SetNumberOfTuples(n);
    std::copy(a.values.begin(), a.values.end(), arr->GetPointer(0));
    poly->GetPointData()->AddArray(arr);
  }
  for (const auto& a : data.int_arrays) {
    vtkNew<vtkIntArray> arr;  // Int32
    arr->SetName(a.name.c_str());
    arr->SetNumberOfComponents(a.components);
    arr->SetNumberOfTuples(n);
    std::copy(a.values.begin(), a.values.end(), arr->GetPointer(0));
    poly->GetPointData()->AddArray(arr);
  }
  for (const auto& [name, strings] : data.field_strings) {
    vtkNew<vtkStringArray> arr;
    arr->SetName(name.c_str());
    arr->SetNumberOfValues(static_cast<vtkIdType>(strings.size()));
    for (size_t i = 0; i < strings.size(); ++i) {
      arr->SetValue(static_cast<vtkIdType>(i), strings[i]);
    }
    poly->GetFieldData()->AddArray(arr);
  }
  return poly;
}

void write_vtp(const vtkSmartPointer<vtkPolyData>& poly, const fs::path& path,
               Compression compression) {
  const fs::path tmp = path.string() + ".tmp";
  vtkNew<MessageCollector> messages;
  vtkNew<MessageCollector> pipeline;
  vtkNew<vtkXMLPolyDataWriter> writer;
  observe(writer, messages);
  observe(writer->GetExecutive(), pipeline);
  writer->SetInputData(poly);
  writer->SetFileName(tmp.string().c_str());
  writer->SetDataModeToAppended();
  writer->EncodeAppendedDataOff();
  writer->SetHeaderTypeToUInt64();
  switch (compression) {
    case Compression::none:
      writer->SetCompressor(nullptr);
      break;
    case Compression::lz4: {
      vtkNew<vtkLZ4DataCompressor> c;
      writer->SetCompressor(c);
      break;
    }
    case Compression::zlib: {
      vtkNew<vtkZLibDataCompressor> c;
      writer->SetCompressor(c);
      break;
    }
  }
  const int ok = writer->Write();
  if (!ok || messages->has_errors() || pipeline->has_errors() || writer->GetErrorCode() != 0) {
    remove_temporary(tmp);
    throw Error(with_vtk_messages("cannot write VTK file '" + path.string() +
                                      "': vtkXMLPolyDataWriter failed on '" + tmp.string() + "'",
                                  *messages, pipeline));
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) {
    remove_temporary(tmp);
    throw Error("cannot write VTK file '" + path.string() + "': renaming '" + tmp.string() +
                "' failed: " + ec.message());
  }
}

}  // namespace

Compression compression_from_string(const std::string& s) {
  if (s == "none") return Compression::none;
  if (s == "lz4") return Compression::lz4;
  if (s == "zlib") return Compression::zlib;
  throw Error("unknown VTK compression '" + s + "' (valid: none, lz4, zlib)");
}

VtkSeries::VtkSeries(std::string directory, std::string case_name, Compression compression,
                     std::vector<SeriesEntry> entries, double keep_until, bool collection)
    : directory_(std::move(directory)),
      case_name_(std::move(case_name)),
      compression_(compression),
      collection_(collection) {
  if (directory_.empty()) throw Error("VTK output: empty output directory name");
  if (case_name_.empty() || case_name_.find_first_of("/\\") != std::string::npos) {
    throw Error("VTK output: invalid case name '" + case_name_ + "' for '" + directory_ +
                "' (it must be a non-empty name without '/')");
  }
  create_directories(directory_, "VTK output");

  // Restart: keep what was written up to the restart time, drop (and delete) later frames.
  const double limit = keep_until + 1e-12 * std::abs(keep_until);
  std::vector<SeriesEntry> dropped;
  for (auto& e : entries) {
    if (e.time <= limit) {
      entries_.push_back(std::move(e));
    } else {
      dropped.push_back(std::move(e));
    }
  }
  if (!collection_) return;
  std::set<std::string> kept_files;
  for (const auto& e : entries_) kept_files.insert(e.file);
  for (const auto& e : dropped) {
    if (kept_files.count(e.file) || !is_contained_relative(e.file)) continue;
    const fs::path stale = fs::path(directory_) / e.file;
    std::error_code ec;
    if (fs::is_regular_file(stale, ec) && !fs::remove(stale, ec) && ec) {
      throw Error("VTK output: cannot delete stale file '" + stale.string() +
                  "' of a frame after the restart time: " + ec.message());
    }
  }
  commit();
}

VtkSeries::~VtkSeries() = default;

std::string VtkSeries::pvd_path() const {
  return (fs::path(directory_) / (case_name_ + ".pvd")).string();
}

void VtkSeries::write_part(int frame, double time, const std::string& part, const PolyData& data) {
  check_part_name(part);
  if (frame < 0) {
    throw Error("VTK output: negative frame number " + std::to_string(frame) + " for part '" +
                part + "' in '" + directory_ + "'");
  }
  if (!std::isfinite(time)) {
    throw Error("VTK output: non-finite time for part '" + part + "' frame " +
                std::to_string(frame) + " in '" + directory_ + "'");
  }
  const std::string rel = frame_file(part, frame);
  const fs::path path = fs::path(directory_) / rel;
  check_poly_data(data, path.string());
  create_directories(path.parent_path(), "VTK part");
  write_vtp(to_vtk(data), path, compression_);

  for (auto& e : entries_) {
    if (e.part == part && e.file == rel) {
      e.time = time;
      return;
    }
  }
  entries_.push_back(SeriesEntry{time, part, rel});
}

void VtkSeries::write_piece(int frame, double time, const std::string& part, int piece, int pieces,
                            const PolyData& data) {
  check_part_name(part);
  if (frame < 0 || piece < 0 || piece >= pieces || !std::isfinite(time))
    throw Error("VTK output: piece " + std::to_string(piece) + " of " + std::to_string(pieces) +
                " of part '" + part + "' frame " + std::to_string(frame) + " in '" + directory_ +
                "': bad frame, piece or time");
  const std::string rel = frame_file(part, frame);  // <part>/<part>_<frame>.vtp
  const std::string stem = rel.substr(0, rel.size() - 4);
  auto piece_name = [&](int k) { return stem + "_p" + std::to_string(k) + ".vtp"; };
  const fs::path path = fs::path(directory_) / piece_name(piece);
  check_poly_data(data, path.string());
  create_directories(path.parent_path(), "VTK part");
  write_vtp(to_vtk(data), path, compression_);
  if (piece != 0) return;
  // The index of the pieces: the arrays by name, type and components, as every piece has them.
  const int one = 1;
  const bool little = *reinterpret_cast<const char*>(&one) == 1;
  std::string xml =
      "<?xml version=\"1.0\"?>\n<VTKFile type=\"PPolyData\" version=\"1.0\" byte_order=\"";
  xml += little ? "LittleEndian" : "BigEndian";
  xml += "\" header_type=\"UInt64\">\n  <PPolyData GhostLevel=\"0\">\n    <PPointData>\n";
  auto array = [&](const std::string& type, const std::string& name, int comps) {
    xml += "      <PDataArray type=\"" + type + "\" Name=\"" + name + "\" NumberOfComponents=\"" +
           std::to_string(comps) + "\"/>\n";
  };
  for (const PointArray& a : data.point_arrays) array("Float64", a.name, a.components);
  for (const IntArray& a : data.int_arrays) array("Int32", a.name, a.components);
  xml +=
      "    </PPointData>\n    <PPoints>\n      <PDataArray type=\"Float64\" "
      "NumberOfComponents=\"3\"/>\n    </PPoints>\n";
  for (int k = 0; k < pieces; ++k)
    xml += "    <Piece Source=\"" + fs::path(piece_name(k)).filename().string() + "\"/>\n";
  xml += "  </PPolyData>\n</VTKFile>\n";
  const std::string index = stem + ".pvtp";
  write_file_atomically(fs::path(directory_) / index, xml);
  for (auto& e : entries_)
    if (e.part == part && e.file == index) {
      e.time = time;
      return;
    }
  entries_.push_back(SeriesEntry{time, part, index});
}

void VtkSeries::add_entry(const SeriesEntry& entry) {
  check_part_name(entry.part);
  if (!std::isfinite(entry.time)) {
    throw Error("VTK output: non-finite time for part '" + entry.part + "' in '" + directory_ +
                "'");
  }
  entries_.push_back(entry);
}

void VtkSeries::commit() {
  if (!collection_) return;
  // Part index: order of first appearance of the part name.
  std::vector<std::string> parts;
  auto part_index = [&](const std::string& name) -> int {
    auto it = std::find(parts.begin(), parts.end(), name);
    if (it != parts.end()) return static_cast<int>(it - parts.begin());
    parts.push_back(name);
    return static_cast<int>(parts.size()) - 1;
  };
  struct Row {
    double time;
    int part;
    size_t order;
  };
  std::vector<Row> rows;
  rows.reserve(entries_.size());
  for (size_t i = 0; i < entries_.size(); ++i) {
    rows.push_back(Row{entries_[i].time, part_index(entries_[i].part), i});
  }
  std::stable_sort(rows.begin(), rows.end(), [](const Row& a, const Row& b) {
    if (a.time != b.time) return a.time < b.time;
    return a.part < b.part;
  });

  const int one = 1;
  const bool little = *reinterpret_cast<const char*>(&one) == 1;
  std::string xml;
  xml.reserve(128 + rows.size() * 96);
  xml += "<?xml version=\"1.0\"?>\n";
  xml += "<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"";
  xml += little ? "LittleEndian" : "BigEndian";
  xml += "\">\n  <Collection>\n";
  for (const Row& r : rows) {
    const SeriesEntry& e = entries_[r.order];
    // (name: what ParaView calls the part's block, in the Pipeline Browser and the Multiblock
    // Inspector.)
    xml += "    <DataSet timestep=\"" + format_time(e.time) + "\" group=\"\" part=\"" +
           std::to_string(r.part) + "\" name=\"" + xml_escape(e.part) + "\" file=\"" +
           xml_escape(e.file) + "\"/>\n";
  }
  xml += "  </Collection>\n</VTKFile>\n";
  write_file_atomically(pvd_path(), xml);
}

ReadBack read_vtp(const std::string& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw Error("cannot read VTK file '" + path + "': no such file");
  if (!fs::is_regular_file(path, ec)) {
    throw Error("cannot read VTK file '" + path + "': not a regular file");
  }

  vtkNew<MessageCollector> messages;
  vtkNew<MessageCollector> pipeline;
  vtkNew<vtkXMLPolyDataReader> reader;
  observe(reader, messages);
  observe(reader->GetExecutive(), pipeline);
  reader->SetReaderErrorObserver(messages);
  reader->SetParserErrorObserver(messages);
  reader->SetFileName(path.c_str());
  reader->Update();
  vtkPolyData* poly = reader->GetOutput();
  if (messages->has_errors() || pipeline->has_errors() || reader->GetErrorCode() != 0 || !poly) {
    throw Error(with_vtk_messages(
        "cannot read VTK file '" + path + "': vtkXMLPolyDataReader failed", *messages, pipeline));
  }

  ReadBack out;
  const vtkIdType n = poly->GetNumberOfPoints();
  out.points.resize(static_cast<size_t>(3 * n));
  for (vtkIdType i = 0; i < n; ++i) poly->GetPoint(i, &out.points[static_cast<size_t>(3 * i)]);

  vtkPointData* pd = poly->GetPointData();
  for (int a = 0; pd && a < pd->GetNumberOfArrays(); ++a) {
    vtkDataArray* arr = pd->GetArray(a);
    if (!arr) continue;  // not numeric
    PointArray p;
    p.name = arr->GetName() ? arr->GetName() : "";
    p.components = arr->GetNumberOfComponents();
    const vtkIdType tuples = arr->GetNumberOfTuples();
    p.values.resize(static_cast<size_t>(tuples) * static_cast<size_t>(p.components));
    size_t k = 0;
    for (vtkIdType t = 0; t < tuples; ++t) {
      for (int c = 0; c < p.components; ++c) p.values[k++] = arr->GetComponent(t, c);
    }
    out.arrays.push_back(std::move(p));
  }

  vtkFieldData* fd = poly->GetFieldData();
  for (int a = 0; fd && a < fd->GetNumberOfArrays(); ++a) {
    auto* s = vtkStringArray::SafeDownCast(fd->GetAbstractArray(a));
    if (!s) continue;
    std::vector<std::string> values(static_cast<size_t>(s->GetNumberOfValues()));
    for (vtkIdType i = 0; i < s->GetNumberOfValues(); ++i) {
      values[static_cast<size_t>(i)] = s->GetValue(i);
    }
    out.field_strings.emplace_back(s->GetName() ? s->GetName() : "", std::move(values));
  }
  out.num_cells = static_cast<int>(poly->GetNumberOfCells());
  return out;
}

std::vector<SeriesEntry> read_pvd(const std::string& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw Error("cannot read VTK collection '" + path + "': no such file");
  if (!fs::is_regular_file(path, ec)) {
    throw Error("cannot read VTK collection '" + path + "': not a regular file");
  }
  auto fail = [&](const std::string& what) -> Error {
    return Error("cannot read VTK collection '" + path + "': " + what);
  };

  vtkNew<MessageCollector> messages;
  vtkNew<vtkXMLDataParser> parser;
  observe(parser, messages);
  parser->SetFileName(path.c_str());
  if (!parser->Parse() || messages->has_errors()) {
    throw fail(with_vtk_messages("malformed XML", *messages));
  }
  vtkXMLDataElement* root = parser->GetRootElement();
  if (!root || !root->GetName() || std::strcmp(root->GetName(), "VTKFile") != 0) {
    throw fail("the root element is not <VTKFile>");
  }
  const char* type = root->GetAttribute("type");
  if (!type || std::strcmp(type, "Collection") != 0) {
    throw fail("<VTKFile> has type '" + std::string(type ? type : "") + "', expected 'Collection'");
  }
  vtkXMLDataElement* collection = root->FindNestedElementWithName("Collection");
  if (!collection) throw fail("no <Collection> element");

  std::vector<SeriesEntry> entries;
  for (int i = 0; i < collection->GetNumberOfNestedElements(); ++i) {
    vtkXMLDataElement* ds = collection->GetNestedElement(i);
    if (!ds->GetName() || std::strcmp(ds->GetName(), "DataSet") != 0) continue;
    const std::string where = "<DataSet> number " + std::to_string(entries.size() + 1);
    const char* ts = ds->GetAttribute("timestep");
    const char* file = ds->GetAttribute("file");
    if (!file || !*file) throw fail(where + " has no 'file' attribute");
    SeriesEntry e;
    if (ts) {
      char* end = nullptr;
      errno = 0;
      e.time = std::strtod(ts, &end);
      while (end && (*end == ' ' || *end == '\t' || *end == '\n' || *end == '\r')) ++end;
      if (end == ts || !end || *end != '\0' || errno == ERANGE || !std::isfinite(e.time)) {
        throw fail(where + " has an invalid timestep '" + std::string(ts) + "'");
      }
    }
    e.file = file;
    // The part's name: its `name`, else the file's folder (<part>/<part>_<frame>.vtp), else the
    // index.
    const fs::path fp(e.file);
    if (const char* name = ds->GetAttribute("name"); name && *name) {
      e.part = name;
    } else if (fp.has_parent_path()) {
      e.part = fp.parent_path().filename().string();
    } else {
      const char* part = ds->GetAttribute("part");
      e.part = part ? std::string("part") + part : std::string("part0");
    }
    entries.push_back(std::move(e));
  }
  return entries;
}

}  // namespace wetsep::io
