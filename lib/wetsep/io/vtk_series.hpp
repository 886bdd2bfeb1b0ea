// VTK output: one <case>.pvd collection with parts (solids, walls, later fluid), one .vtp per part
// and frame. This header is plain data; only vtk_series.cpp includes VTK.
#pragma once

#include <memory>
#include <string>
#include <vector>

namespace wetsep::io {

enum class Compression { none, lz4, zlib };
Compression compression_from_string(const std::string& s);  // throws wetsep::Error

// A named point array: `components` values per point, row-major (point 0's components first).
struct PointArray {
  std::string name;
  int components = 1;
  std::vector<double> values;  // written as Float64
};
struct IntArray {
  std::string name;
  int components = 1;
  std::vector<int> values;  // written as Int32
};

// Points (particles) or a triangle surface; `triangles` empty means a vertex cloud.
struct PolyData {
  std::vector<double> points;            // x0 y0 z0 x1 y1 z1 ...
  std::vector<int> triangles;            // i0 j0 k0 i1 j1 k1 ...
  std::vector<PointArray> point_arrays;  // one value set per point
  std::vector<IntArray> int_arrays;      // one value set per point
  std::vector<std::pair<std::string, std::vector<std::string>>> field_strings;  // e.g. class_names
};

// One entry of the .pvd collection.
struct SeriesEntry {
  double time = 0.0;
  std::string part;  // "solids", "walls", "fluid", ...
  std::string file;  // relative to the output directory
};

class VtkSeries {
 public:
  // `directory` is created if missing. `case_name` names <case>.pvd. `entries` restores the
  // collection of an earlier run (restart); entries with time > `keep_until` are dropped.
  // collection = false: a writer of pieces only (a rank other than 0 of a run across ranks),
  // which neither writes the .pvd nor deletes a restart's later frames.
  VtkSeries(std::string directory, std::string case_name, Compression compression,
            std::vector<SeriesEntry> entries = {}, double keep_until = 1e300,
            bool collection = true);
  ~VtkSeries();
  VtkSeries(const VtkSeries&) = delete;
  VtkSeries& operator=(const VtkSeries&) = delete;

  // Write one part of frame `frame` at simulation `time` (file <part>/<part>_<frame>.vtp, written
  // to a temporary name and renamed). Does not touch the .pvd.
  void write_part(int frame, double time, const std::string& part, const PolyData& data);
  // One piece of a part written by several processes (a run across ranks): piece k of n as
  // <part>/<part>_<frame>_p<k>.vtp, the arrays of every piece alike. Piece 0's writer also writes
  // <part>/<part>_<frame>.pvtp, which names all n pieces, and lists it under `part` at `time`
  // (the .pvd then has one entry per part and frame). Does not touch the .pvd.
  void write_piece(int frame, double time, const std::string& part, int piece, int pieces,
                   const PolyData& data);
  // List an already written file under `part` at `time` as well (a fixed wall is written once
  // and referenced by every frame). Does not touch the .pvd.
  void add_entry(const SeriesEntry& entry);
  // Rewrite the .pvd with every part written so far, atomically (temporary file + rename).
  void commit();

  const std::vector<SeriesEntry>& entries() const { return entries_; }
  std::string pvd_path() const;

 private:
  std::string directory_;
  std::string case_name_;
  Compression compression_;
  std::vector<SeriesEntry> entries_;
  bool collection_ = true;
};

// Read a .vtp back (tests, restart checks): points, and the named arrays as doubles.
struct ReadBack {
  std::vector<double> points;
  std::vector<PointArray> arrays;  // int arrays converted to double
  std::vector<std::pair<std::string, std::vector<std::string>>> field_strings;
  int num_cells = 0;
};
ReadBack read_vtp(const std::string& path);  // throws wetsep::Error

// Parse a .pvd collection (throws wetsep::Error on a missing or malformed file).
std::vector<SeriesEntry> read_pvd(const std::string& path);

}  // namespace wetsep::io
