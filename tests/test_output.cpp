// Output sinks: frame files (PLY, VTK, CSV), stats.json, atomic writes and the --out
// folder rules.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <map>
#include <random>
#include <regex>
#include <stdexcept>
#include <sstream>
#include <string>
#include <vector>

#include <unistd.h>

#include <nlohmann/json.hpp>

#include "drape/error.hpp"
#include "output/atomic_file.hpp"
#include "output/csv_writer.hpp"
#include "output/frame.hpp"
#include "output/frame_sink.hpp"
#include "output/output_dir.hpp"
#include "output/ply_writer.hpp"
#include "output/stats_writer.hpp"
#include "output/vtk_writer.hpp"

namespace fs = std::filesystem;
using namespace drape;

namespace {

// A fresh directory under the system temp dir, removed with everything in it.
class TempDir {
 public:
  TempDir() {
    static std::atomic<int> counter{0};
    std::random_device rd;
    path_ = fs::temp_directory_path() /
            ("drape_test_output_" + std::to_string(::getpid()) + "_" +
             std::to_string(counter++) + "_" + std::to_string(rd()));
    fs::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    fs::permissions(path_, fs::perms::owner_all, fs::perm_options::add, ec);
    fs::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

std::string read_all(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

void write_plain(const fs::path& path, const std::string& contents) {
  std::ofstream out(path, std::ios::binary);
  out << contents;
}

std::vector<std::string> names_in(const fs::path& dir) {
  std::vector<std::string> names;
  for (const auto& entry : fs::directory_iterator(dir)) names.push_back(entry.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

// Every file's bytes, to show a folder was left exactly as it was.
std::map<std::string, std::string> snapshot(const fs::path& dir) {
  std::map<std::string, std::string> files;
  for (const auto& entry : fs::directory_iterator(dir)) {
    files[entry.path().filename().string()] = read_all(entry.path());
  }
  return files;
}

bool same_bits(double a, double b) {
  std::uint64_t x = 0, y = 0;
  std::memcpy(&x, &a, sizeof x);
  std::memcpy(&y, &b, sizeof y);
  return x == y;
}

const FrameStamp kStamp{3, 30, 0.1};

// Values chosen to break any fixed-precision or locale-dependent formatting.
ParticleSnapshot sample_frame() {
  ParticleSnapshot f;
  f.ids = {2, 5, 7};
  f.positions = {{0.1, 1.0 / 3.0, 1e-300}, {-0.0, -9.81, 1e-7}, {123456789.125, 5e-324, 1e300}};
  f.velocities = {{2.0 / 3.0, -0.1, 0.0}, {1.0, 2.0, 3.0}, {std::nextafter(1.0, 2.0), -1e-10, 42.0}};
  f.radii = {0.01, 0.02, 0.0};
  return f;
}

ParticleSnapshot cloth_frame() {
  ParticleSnapshot f = sample_frame();
  f.triangles = {{0, 1, 2}, {2, 1, 0}};
  return f;
}

std::vector<std::string> split(const std::string& text, char separator) {
  std::vector<std::string> parts;
  std::string part;
  std::istringstream in(text);
  while (std::getline(in, part, separator)) parts.push_back(part);
  return parts;
}

std::size_t count_of(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (auto pos = text.find(what); pos != std::string::npos; pos = text.find(what, pos + 1)) ++n;
  return n;
}

template <typename T>
T read_le(const std::string& bytes, std::size_t& offset) {
  // The test host is little-endian (x86-64/aarch64), so a plain copy reads the file.
  T value;
  std::memcpy(&value, bytes.data() + offset, sizeof value);
  offset += sizeof value;
  return value;
}

SimulationStats sample_stats() {
  SimulationStats s;
  s.step = 10;
  s.time = 0.1;
  s.dt = 1e-3;
  s.kinetic_energy = 1.0 / 3.0;
  s.potential_energy = -9.81;
  s.momentum = {0.1, -0.0, 1e-300};
  s.max_speed = 2.5;
  s.particles = 3;
  s.force_evaluations = 20;
  s.stage_seconds = {{"integrate", 0.25}, {"output", 0.125}};
  s.contacts = 4;
  s.broad_phase_builds = 2;
  s.cg_iterations = 17;
  s.cg_residual = 1e-9;
  s.cg_failures = 1;
  s.rejected_steps = 5;
  return s;
}

RunDescription sample_run() {
  RunDescription run;
  run.scene = "flag";
  run.drape_version = "9.8.7";
  run.integrator = "implicit_euler";
  run.backend = "cpu";
  run.device = "host \"cpu\"";
  run.precision = "float64";
  return run;
}

}  // namespace

// ---- PLY ----------------------------------------------------------------------------

TEST(PlyWriter, HeaderIsExact) {
  EXPECT_EQ(ply_header(sample_frame(), kStamp),
            "ply\n"
            "format binary_little_endian 1.0\n"
            "comment drape frame 3 step 30 time 0.1\n"
            "element vertex 3\n"
            "property double x\n"
            "property double y\n"
            "property double z\n"
            "property double vx\n"
            "property double vy\n"
            "property double vz\n"
            "property double radius\n"
            "property int id\n"
            "end_header\n");
}

TEST(PlyWriter, PayloadReadsBackToTheSameDoubles) {
  TempDir dir;
  const ParticleSnapshot frame = cloth_frame();
  const fs::path path = dir.path() / "f.ply";
  write_ply(path, frame, kStamp);

  const std::string bytes = read_all(path);
  const std::string header = ply_header(frame, kStamp);
  ASSERT_EQ(bytes.compare(0, header.size(), header), 0);
  EXPECT_NE(header.find("element face 2\nproperty list uchar int vertex_indices\nend_header\n"),
            std::string::npos);
  ASSERT_EQ(bytes.size(), header.size() + 3 * (7 * 8 + 4) + 2 * (1 + 3 * 4));

  std::size_t at = header.size();
  for (std::size_t i = 0; i < 3; ++i) {
    for (int k = 0; k < 3; ++k) EXPECT_TRUE(same_bits(read_le<double>(bytes, at), frame.positions[i][k]));
    for (int k = 0; k < 3; ++k) EXPECT_TRUE(same_bits(read_le<double>(bytes, at), frame.velocities[i][k]));
    EXPECT_TRUE(same_bits(read_le<double>(bytes, at), frame.radii[i]));
    EXPECT_EQ(read_le<std::int32_t>(bytes, at), frame.ids[i]);
  }
  for (const auto& triangle : frame.triangles) {
    EXPECT_EQ(read_le<std::uint8_t>(bytes, at), 3);
    for (int k = 0; k < 3; ++k) EXPECT_EQ(read_le<std::int32_t>(bytes, at), triangle[k]);
  }
  EXPECT_EQ(at, bytes.size());
}

TEST(PlyWriter, EmptyFrameIsValid) {
  TempDir dir;
  ParticleSnapshot empty;
  write_ply(dir.path() / "e.ply", empty, kStamp);
  EXPECT_EQ(read_all(dir.path() / "e.ply"), ply_header(empty, kStamp));
  EXPECT_NE(ply_header(empty, kStamp).find("element vertex 0\n"), std::string::npos);
}

TEST(PlyWriter, RefusesInconsistentFrames) {
  TempDir dir;
  ParticleSnapshot short_radii = sample_frame();
  short_radii.radii.pop_back();
  EXPECT_THROW(write_ply(dir.path() / "a.ply", short_radii, kStamp), Error);

  ParticleSnapshot unsorted = sample_frame();
  std::swap(unsorted.ids[0], unsorted.ids[1]);
  EXPECT_THROW(write_ply(dir.path() / "b.ply", unsorted, kStamp), Error);

  ParticleSnapshot bad_triangle = sample_frame();
  bad_triangle.triangles = {{0, 1, 3}};
  EXPECT_THROW(write_ply(dir.path() / "c.ply", bad_triangle, kStamp), Error);

  EXPECT_TRUE(fs::is_empty(dir.path()));  // nothing half-written left behind
}

// ---- CSV ----------------------------------------------------------------------------

TEST(CsvWriter, HeaderRowsInIdOrderAndExactRoundTrip) {
  TempDir dir;
  const ParticleSnapshot frame = sample_frame();
  const fs::path path = dir.path() / "f.csv";
  write_csv(path, frame, kStamp);

  const std::vector<std::string> lines = split(read_all(path), '\n');
  ASSERT_EQ(lines.size(), 4u);
  EXPECT_EQ(lines[0], "id,x,y,z,vx,vy,vz,radius");
  for (std::size_t i = 0; i < 3; ++i) {
    const std::vector<std::string> cells = split(lines[i + 1], ',');
    ASSERT_EQ(cells.size(), 8u) << lines[i + 1];
    EXPECT_TRUE(same_bits(std::strtod(cells[7].c_str(), nullptr), frame.radii[i])) << cells[7];
    EXPECT_EQ(std::stoll(cells[0]), frame.ids[i]);
    for (int k = 0; k < 3; ++k) {
      const double x = std::strtod(cells[1 + k].c_str(), nullptr);
      const double v = std::strtod(cells[4 + k].c_str(), nullptr);
      EXPECT_TRUE(same_bits(x, frame.positions[i][k])) << cells[1 + k];
      EXPECT_TRUE(same_bits(v, frame.velocities[i][k])) << cells[4 + k];
    }
  }
}

TEST(CsvWriter, UsesShortestForm) {
  TempDir dir;
  ParticleSnapshot frame;
  frame.ids = {1};
  frame.positions = {{0.1, -9.81, -0.0}};
  frame.velocities = {{1e-7, 1.0 / 3.0, 100.0}};
  frame.radii = {0.5};
  write_csv(dir.path() / "f.csv", frame, kStamp);
  EXPECT_EQ(read_all(dir.path() / "f.csv"),
            "id,x,y,z,vx,vy,vz,radius\n1,0.1,-9.81,-0,1e-07,0.3333333333333333,100,0.5\n");
}

// ---- VTK ----------------------------------------------------------------------------

TEST(VtkWriter, AsciiPolyDataHasPointsCellsAndArrays) {
  TempDir dir;
  const fs::path path = dir.path() / "f.vtp";
  write_vtp(path, cloth_frame(), kStamp, VtkEncoding::Ascii);
  const std::string text = read_all(path);

  EXPECT_EQ(text.rfind("<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\"", 0), 0u);
  EXPECT_NE(text.find("NumberOfPoints=\"3\" NumberOfVerts=\"3\""), std::string::npos);
  EXPECT_NE(text.find("NumberOfPolys=\"2\""), std::string::npos);
  EXPECT_NE(text.find("Name=\"velocity\" NumberOfComponents=\"3\""), std::string::npos);
  EXPECT_NE(text.find("Name=\"radius\""), std::string::npos);
  EXPECT_NE(text.find("Name=\"id\""), std::string::npos);
  EXPECT_NE(text.find("Name=\"TimeValue\" NumberOfTuples=\"1\" format=\"ascii\">0.1<"), std::string::npos);
  EXPECT_NE(text.find("<Points>"), std::string::npos);
  EXPECT_NE(text.find("          0 1 2\n          2 1 0\n"), std::string::npos);  // polys
  EXPECT_NE(text.find("          3\n          6\n"), std::string::npos);            // poly offsets
  EXPECT_NE(text.find("          0.1 0.3333333333333333 1e-300\n"), std::string::npos);
  // Balanced elements: every opened DataArray is closed.
  EXPECT_EQ(count_of(text, "<DataArray"), count_of(text, "</DataArray>"));
  EXPECT_EQ(count_of(text, "<DataArray"), 9u);  // time, 3 point arrays, points, 2 verts, 2 polys
  EXPECT_EQ(text.substr(text.size() - 11), "</VTKFile>\n");
}

std::string fmt_piece(const ParticleSnapshot& frame) {
  return "<Piece NumberOfPoints=\"" + std::to_string(frame.ids.size()) + "\" NumberOfVerts=\"" +
         std::to_string(frame.ids.size()) + "\" NumberOfLines=\"0\" NumberOfStrips=\"0\" NumberOfPolys=\"" +
         std::to_string(frame.triangles.size()) + "\">";
}

// An independent reader of the binary file: the XML attributes by regular expression,
// the appended block by the VTK file format's rules (offsets count from the byte after
// "_"; each array is a header_type byte count, then the values).
struct VtpArray {
  std::string section, type, format;  // section: PointData, Points, Verts or Polys
  int components = 1;
  std::string bytes;  // the values, as stored
};

std::map<std::string, VtpArray> read_appended_vtp(const std::string& text, std::map<std::string, std::string>& file_attributes) {
  const std::regex attribute("([A-Za-z_]+)=\"([^\"]*)\"");
  const auto attributes_of = [&](const std::string& tag) {
    std::map<std::string, std::string> out;
    for (std::sregex_iterator it(tag.begin(), tag.end(), attribute), end; it != end; ++it) out[(*it)[1]] = (*it)[2];
    return out;
  };
  const std::size_t file_tag = text.find("<VTKFile");
  file_attributes = attributes_of(text.substr(file_tag, text.find('>', file_tag) - file_tag));
  const std::string opening = "<AppendedData encoding=\"raw\">";
  const std::size_t appended = text.find(opening);
  if (appended == std::string::npos) throw std::runtime_error("no raw AppendedData");
  const std::size_t data = text.find('_', appended + opening.size()) + 1;

  std::map<std::string, VtpArray> arrays;
  std::string section;
  for (std::size_t at = text.find('<'); at < appended; at = text.find('<', at + 1)) {
    const std::string tag = text.substr(at, text.find('>', at) - at);
    for (const char* name : {"PointData", "Points", "Verts", "Polys"})
      if (tag.rfind(std::string("<") + name, 0) == 0 && tag.size() >= std::strlen(name) + 1 &&
          (tag.size() == std::strlen(name) + 1 || tag[std::strlen(name) + 1] == ' '))
        section = name;
    if (tag.rfind("<DataArray", 0) != 0) continue;
    auto a = attributes_of(tag);
    if (a.count("Name") && a["Name"] == "TimeValue") continue;  // FieldData, inline
    VtpArray array;
    array.section = section;
    array.type = a["type"];
    array.format = a["format"];
    if (a.count("NumberOfComponents")) array.components = std::stoi(a["NumberOfComponents"]);
    std::size_t offset = data + std::stoull(a.at("offset"));
    const auto size = read_le<std::uint64_t>(text, offset);
    if (offset + size > text.size()) throw std::runtime_error("array runs past the end of the file");
    array.bytes = text.substr(offset, size);
    arrays[section + "/" + (a.count("Name") ? a["Name"] : std::string("points"))] = array;
  }
  return arrays;
}

template <typename T>
std::vector<T> values_of(const VtpArray& array) {
  std::vector<T> out(array.bytes.size() / sizeof(T));
  std::size_t at = 0;
  for (T& v : out) v = read_le<T>(array.bytes, at);
  return out;
}

TEST(VtkWriter, BinaryArraysReadBackBitExactWithAnIndependentReader) {
  TempDir dir;
  const fs::path path = dir.path() / "f.vtp";
  const ParticleSnapshot frame = cloth_frame();
  write_vtp(path, frame, kStamp);
  const std::string text = read_all(path);

  std::map<std::string, std::string> file;
  const auto arrays = read_appended_vtp(text, file);
  EXPECT_EQ(file["type"], "PolyData");
  EXPECT_EQ(file["byte_order"], "LittleEndian");  // the test hosts are little-endian
  EXPECT_EQ(file["header_type"], "UInt64");
  EXPECT_NE(text.find("Name=\"TimeValue\" NumberOfTuples=\"1\" format=\"ascii\">0.1<"), std::string::npos);
  EXPECT_EQ(text.substr(text.size() - 11), "</VTKFile>\n");
  ASSERT_EQ(arrays.size(), 8u);
  for (const auto& [name, array] : arrays) EXPECT_EQ(array.format, "appended") << name;

  const VtpArray& points = arrays.at("Points/points");
  const VtpArray& velocity = arrays.at("PointData/velocity");
  ASSERT_EQ(points.type, "Float64");
  ASSERT_EQ(points.components, 3);
  ASSERT_EQ(velocity.components, 3);
  const auto x = values_of<double>(points), v = values_of<double>(velocity);
  ASSERT_EQ(x.size(), 3 * frame.ids.size());
  ASSERT_EQ(v.size(), 3 * frame.ids.size());
  for (std::size_t i = 0; i < frame.ids.size(); ++i)
    for (std::size_t k = 0; k < 3; ++k) {
      EXPECT_TRUE(same_bits(x[3 * i + k], frame.positions[i][k])) << i << " " << k;
      EXPECT_TRUE(same_bits(v[3 * i + k], frame.velocities[i][k])) << i << " " << k;
    }
  const auto radius = values_of<double>(arrays.at("PointData/radius"));
  ASSERT_EQ(radius.size(), frame.radii.size());
  for (std::size_t i = 0; i < radius.size(); ++i) EXPECT_TRUE(same_bits(radius[i], frame.radii[i]));
  EXPECT_EQ(arrays.at("PointData/id").type, "Int64");
  EXPECT_EQ(values_of<std::int64_t>(arrays.at("PointData/id")), frame.ids);

  // Cells: vertex i is point i; triangle k ends at 3(k + 1) in the connectivity.
  const auto verts = values_of<std::int64_t>(arrays.at("Verts/connectivity"));
  const auto vert_ends = values_of<std::int64_t>(arrays.at("Verts/offsets"));
  ASSERT_EQ(verts.size(), frame.ids.size());
  for (std::size_t i = 0; i < verts.size(); ++i) {
    EXPECT_EQ(verts[i], static_cast<std::int64_t>(i));
    EXPECT_EQ(vert_ends[i], static_cast<std::int64_t>(i + 1));
  }
  const VtpArray& polys = arrays.at("Polys/connectivity");
  EXPECT_EQ(polys.components, 1);
  const auto corners = values_of<std::int64_t>(polys);
  const auto poly_ends = values_of<std::int64_t>(arrays.at("Polys/offsets"));
  ASSERT_EQ(corners.size(), 3 * frame.triangles.size());
  ASSERT_EQ(poly_ends.size(), frame.triangles.size());
  for (std::size_t k = 0; k < frame.triangles.size(); ++k) {
    for (std::size_t c = 0; c < 3; ++c) EXPECT_EQ(corners[3 * k + c], frame.triangles[k][c]);
    EXPECT_EQ(poly_ends[k], static_cast<std::int64_t>(3 * (k + 1)));
  }
  // The counts the reader sizes its arrays by agree with the arrays.
  EXPECT_NE(text.find(fmt_piece(frame)), std::string::npos);
}

TEST(FrameSink, VtkKeepsACollectionOfEveryFrameWithItsTime) {
  TempDir dir;
  FrameSink sink(dir.path(), FrameFormat::Vtk);
  const ParticleSnapshot frame = sample_frame();
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(sink.write(frame, {i, 10 * i, 0.1 * i}), dir.path() / frame_file_name(FrameFormat::Vtk, i));
  }
  const std::string pvd = read_all(dir.path() / "frames.pvd");
  EXPECT_NE(pvd.find("<VTKFile type=\"Collection\""), std::string::npos);
  EXPECT_NE(pvd.find("<DataSet timestep=\"0\" group=\"\" part=\"0\" file=\"frame_000000.vtp\"/>"), std::string::npos);
  EXPECT_NE(pvd.find("<DataSet timestep=\"0.1\" group=\"\" part=\"0\" file=\"frame_000001.vtp\"/>"), std::string::npos);
  EXPECT_NE(pvd.find("<DataSet timestep=\"0.2\" group=\"\" part=\"0\" file=\"frame_000002.vtp\"/>"), std::string::npos);
  EXPECT_EQ(count_of(pvd, "<DataSet"), 3u);
  EXPECT_EQ(names_in(dir.path()), (std::vector<std::string>{"frame_000000.vtp", "frame_000001.vtp",
                                                             "frame_000002.vtp", "frames.pvd"}));
}

// ---- FrameSink ----------------------------------------------------------------------

TEST(FrameSink, ParsesFormats) {
  EXPECT_EQ(parse_frame_format("ply"), FrameFormat::Ply);
  EXPECT_EQ(parse_frame_format("vtk"), FrameFormat::Vtk);
  EXPECT_EQ(parse_frame_format("vtk-ascii"), FrameFormat::VtkAscii);
  EXPECT_EQ(parse_frame_format("csv"), FrameFormat::Csv);
  EXPECT_EQ(parse_frame_format("none"), FrameFormat::None);
  try {
    parse_frame_format("obj");
    FAIL() << "expected SceneError";
  } catch (const SceneError& e) {
    EXPECT_STREQ(e.what(), "--format: must be ply, vtk, vtk-ascii, csv or none, got \"obj\"");
    EXPECT_EQ(e.code(), ExitCode::BadInput);
  }
}

TEST(FrameSink, NamesFramesWithSixDigits) {
  EXPECT_EQ(frame_file_name(FrameFormat::Ply, 0), "frame_000000.ply");
  EXPECT_EQ(frame_file_name(FrameFormat::Vtk, 42), "frame_000042.vtp");
  EXPECT_EQ(frame_file_name(FrameFormat::Csv, 1234567), "frame_1234567.csv");
}

TEST(FrameSink, WritesOneFilePerFrameAndNothingForNone) {
  TempDir dir;
  const ParticleSnapshot frame = sample_frame();
  FrameSink ply(dir.path(), FrameFormat::Ply);
  FrameSink csv(dir.path(), FrameFormat::Csv);
  FrameSink none(dir.path(), FrameFormat::None);
  const FrameStamp first{0, 0, 0.0}, later{7, 70, 0.7};
  ply.write(frame, first);
  csv.write(frame, first);
  EXPECT_TRUE(none.write(frame, first).empty());
  ply.write(frame, later);
  EXPECT_EQ(names_in(dir.path()),
            (std::vector<std::string>{"frame_000000.csv", "frame_000000.ply", "frame_000007.ply"}));
  EXPECT_EQ(read_all(dir.path() / "frame_000007.ply").rfind(ply_header(frame, later), 0), 0u);
}

// ---- stats.json ---------------------------------------------------------------------

TEST(StatsWriter, WritesParsableJsonWithEveryKey) {
  TempDir dir;
  const RunDescription run = sample_run();
  OptionalStatsKeys keys;
  keys.cg = keys.contacts = true;
  StatsWriter stats(dir.path(), run, keys);
  stats.flush(0.0);
  auto empty = nlohmann::json::parse(read_all(dir.path() / "stats.json"));
  EXPECT_TRUE(empty["frames"].is_array() && empty["frames"].empty());

  const SimulationStats first = sample_stats();
  SimulationStats second = sample_stats();
  second.step = 20;
  stats.add(first);
  stats.add(second);
  stats.flush(12.375);

  const auto doc = nlohmann::json::parse(read_all(dir.path() / "stats.json"));
  EXPECT_EQ(doc["version"], 1);
  EXPECT_EQ(doc["scene"], run.scene);
  EXPECT_EQ(doc["drape_version"], run.drape_version);
  EXPECT_EQ(doc["integrator"], run.integrator);
  EXPECT_EQ(doc["backend"], run.backend);
  EXPECT_EQ(doc["device"], run.device);
  EXPECT_EQ(doc["precision"], run.precision);
  EXPECT_EQ(doc["wall_seconds"], 12.375);
  ASSERT_EQ(doc["frames"].size(), 2u);
  const auto& f = doc["frames"][0];
  EXPECT_EQ(f["step"], first.step);
  EXPECT_TRUE(same_bits(f["time"].get<double>(), first.time));
  EXPECT_TRUE(same_bits(f["dt"].get<double>(), first.dt));
  EXPECT_TRUE(same_bits(f["kinetic_energy"].get<double>(), first.kinetic_energy));
  EXPECT_TRUE(same_bits(f["potential_energy"].get<double>(), first.potential_energy));
  ASSERT_EQ(f["momentum"].size(), 3u);
  for (std::size_t k = 0; k < 3; ++k) EXPECT_TRUE(same_bits(f["momentum"][k].get<double>(), first.momentum[k]));
  EXPECT_EQ(f["max_speed"], first.max_speed);
  EXPECT_EQ(f["particles"], first.particles);
  EXPECT_EQ(f["force_evaluations"], first.force_evaluations);
  EXPECT_EQ(f["stage_seconds"]["integrate"], 0.25);
  EXPECT_EQ(f["stage_seconds"]["output"], 0.125);
  EXPECT_EQ(f["contacts"], first.contacts);
  EXPECT_EQ(f["broad_phase_builds"], first.broad_phase_builds);
  EXPECT_EQ(f["cg_iterations"], first.cg_iterations);
  EXPECT_TRUE(same_bits(f["cg_residual"].get<double>(), first.cg_residual));
  EXPECT_EQ(f["cg_failures"], first.cg_failures);
  EXPECT_FALSE(f.contains("rejected_steps"));  // not asked for
  EXPECT_EQ(doc["frames"][1]["step"], 20);
}

TEST(StatsWriter, RecordsHaveOnlyTheOptionalKeysAsked) {
  const SimulationStats s = sample_stats();
  const auto bare = stats_record(s, {});
  for (const char* key : {"contacts", "broad_phase_builds", "cg_iterations", "cg_residual", "cg_failures",
                          "rejected_steps"})
    EXPECT_FALSE(bare.contains(key)) << key;
  OptionalStatsKeys adaptive;
  adaptive.rejected_steps = true;
  const auto with_rejections = stats_record(s, adaptive);
  EXPECT_EQ(with_rejections["rejected_steps"], s.rejected_steps);
  EXPECT_EQ(with_rejections.size(), bare.size() + 1);
}

TEST(StatsWriter, OptionalKeysFollowTheScene) {
  Scene scene;
  EXPECT_FALSE(optional_stats_keys(scene).cg || optional_stats_keys(scene).contacts ||
               optional_stats_keys(scene).rejected_steps);
  scene.time.integrator = Integrator::ImplicitEuler;
  scene.contacts.enabled = true;
  scene.time.adaptive.enabled = true;
  const OptionalStatsKeys keys = optional_stats_keys(scene);
  EXPECT_TRUE(keys.cg && keys.contacts && keys.rejected_steps);
}

TEST(StatsWriter, NonFiniteValuesBecomeNull) {
  TempDir dir;
  OptionalStatsKeys keys;
  keys.cg = true;
  StatsWriter stats(dir.path(), sample_run(), keys);
  SimulationStats s = sample_stats();
  s.kinetic_energy = std::numeric_limits<double>::quiet_NaN();
  s.max_speed = std::numeric_limits<double>::infinity();
  s.momentum[0] = -std::numeric_limits<double>::infinity();
  s.cg_residual = std::numeric_limits<double>::quiet_NaN();
  stats.add(s);
  stats.flush(std::numeric_limits<double>::infinity());
  const auto doc = nlohmann::json::parse(read_all(dir.path() / "stats.json"));  // throws if invalid
  const auto& f = doc["frames"][0];
  EXPECT_TRUE(f["kinetic_energy"].is_null());
  EXPECT_TRUE(f["max_speed"].is_null());
  EXPECT_TRUE(f["momentum"][0].is_null());
  EXPECT_TRUE(f["cg_residual"].is_null());
  EXPECT_TRUE(doc["wall_seconds"].is_null());
}

// ---- atomic writes ------------------------------------------------------------------

TEST(AtomicFile, ReplacesAndLeavesNoTempFiles) {
  TempDir dir;
  const fs::path path = dir.path() / "out.txt";
  write_file_atomically(path, "first");
  write_file_atomically(path, "second");
  EXPECT_EQ(read_all(path), "second");

  std::string big(3u << 20, 'x');  // past the writer's buffer, so it is written in pieces
  big[12345] = 'y';
  write_file_atomically(path, big);
  EXPECT_EQ(read_all(path), big);
  EXPECT_EQ(names_in(dir.path()), std::vector<std::string>{"out.txt"});
}

TEST(AtomicFile, AbandonedWriteKeepsTheOldFile) {
  TempDir dir;
  const fs::path path = dir.path() / "out.txt";
  write_file_atomically(path, "old");
  {
    AtomicFileWriter file(path);
    file.write("half of the new");
  }  // no commit: as when an exception unwinds through a writer
  EXPECT_EQ(read_all(path), "old");
  EXPECT_EQ(names_in(dir.path()), std::vector<std::string>{"out.txt"});
}

TEST(AtomicFile, FailureNamesThePathAndReason) {
  TempDir dir;
  const fs::path path = dir.path() / "missing" / "out.txt";
  try {
    write_file_atomically(path, "x");
    FAIL() << "expected Error";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::Failure);
    EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(std::strerror(ENOENT)), std::string::npos) << e.what();
  }
}

// ---- --out folder ------------------------------------------------------------------

TEST(OutputDir, RecognisesOnlyDrapeNames) {
  for (const char* name : {"frame_000000.ply", "frame_1234567.vtp", "frame_000001.csv", "stats.json",
                           "frames.pvd", "preview.png", "checkpoint", "checkpoint_000010.bin",
                           "stats.json.tmp-4242", "frame_000003.ply.tmp-1"}) {
    EXPECT_TRUE(is_drape_output_name(name)) << name;
  }
  for (const char* name : {"frame_notes.csv", "frame_.ply", "frame_000000.txt", "stats.json.bak",
                           "my_stats.json", "scene.json", "preview.jpg", "stats.json.tmp-x"}) {
    EXPECT_FALSE(is_drape_output_name(name)) << name;
  }
}

TEST(OutputDir, CreatesMissingDirectoryWithParents) {
  TempDir dir;
  const fs::path out = dir.path() / "a" / "b" / "run";
  prepare_output_dir(out, false);
  EXPECT_TRUE(fs::is_directory(out));
  EXPECT_TRUE(fs::is_empty(out));  // the write probe is gone
  prepare_output_dir(out, false);  // empty: fine again
}

TEST(OutputDir, RefusesAFile) {
  TempDir dir;
  const fs::path file = dir.path() / "run";
  write_plain(file, "mine");
  try {
    prepare_output_dir(file, true);
    FAIL() << "expected Error";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::BadInput);
    EXPECT_EQ(std::string(e.what()), "--out: " + file.string() + " is a file, not a directory; choose another --out");
  }
  EXPECT_EQ(read_all(file), "mine");
}

TEST(OutputDir, UserFilesAloneAreFine) {
  TempDir dir;
  write_plain(dir.path() / "notes.txt", "mine");
  write_plain(dir.path() / "frame_notes.csv", "mine too");
  prepare_output_dir(dir.path(), false);
  EXPECT_EQ(names_in(dir.path()), (std::vector<std::string>{"frame_notes.csv", "notes.txt"}));
}

TEST(OutputDir, RefusesEarlierOutputAndLeavesItByteIdentical) {
  TempDir dir;
  write_plain(dir.path() / "frame_000000.ply", "old frame");
  write_plain(dir.path() / "stats.json", "{}");
  write_plain(dir.path() / "notes.txt", "mine");
  const auto before = snapshot(dir.path());
  try {
    prepare_output_dir(dir.path(), false);
    FAIL() << "expected Error";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::BadInput);
    EXPECT_EQ(std::string(e.what()),
              "--out: " + dir.path().string() +
                  " already holds drape output (frame_000000.ply, stats.json); pass --overwrite to "
                  "replace it or choose another --out");
  }
  EXPECT_EQ(snapshot(dir.path()), before);
}

TEST(OutputDir, OverwriteDeletesOnlyDrapeFiles) {
  TempDir dir;
  for (const char* name : {"frame_000000.vtp", "frame_000099.vtp", "frames.pvd", "stats.json",
                           "preview.png", "checkpoint_5.bin", "stats.json.tmp-77"}) {
    write_plain(dir.path() / name, "old");
  }
  write_plain(dir.path() / "notes.txt", "mine");
  write_plain(dir.path() / "frame_notes.csv", "mine too");
  fs::create_directory(dir.path() / "frame_000001.ply");  // a folder of the user's
  write_plain(dir.path() / "frame_000001.ply" / "inside", "mine");

  prepare_output_dir(dir.path(), true);
  EXPECT_EQ(names_in(dir.path()), (std::vector<std::string>{"frame_000001.ply", "frame_notes.csv", "notes.txt"}));
  EXPECT_EQ(read_all(dir.path() / "notes.txt"), "mine");
  EXPECT_EQ(read_all(dir.path() / "frame_000001.ply" / "inside"), "mine");
}

TEST(OutputDir, OverwriteRemovesSymlinksNotTheirTargets) {
  TempDir dir;
  const fs::path out = dir.path() / "run";
  fs::create_directory(out);
  write_plain(dir.path() / "precious.json", "keep");
  fs::create_symlink(dir.path() / "precious.json", out / "stats.json");
  prepare_output_dir(out, true);
  EXPECT_TRUE(fs::is_empty(out));
  EXPECT_EQ(read_all(dir.path() / "precious.json"), "keep");
}

TEST(OutputDir, RefusesADirectoryItCannotWriteInto) {
  TempDir dir;
  fs::path target = dir.path() / "locked";
  if (::geteuid() == 0) {
    // Permissions do not stop root; /proc refuses new files even to root.
    target = "/proc";
    if (!fs::is_directory(target)) GTEST_SKIP() << "no /proc to test with";
  } else {
    fs::create_directory(target);
    fs::permissions(target, fs::perms::owner_read | fs::perms::owner_exec);
  }
  try {
    prepare_output_dir(target, false);
    FAIL() << "expected Error";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::BadInput);
    EXPECT_NE(std::string(e.what()).find("--out: cannot write into " + target.string() + ": "),
              std::string::npos)
        << e.what();
  }
}

TEST(OutputDir, RefusesWhenAParentIsAFile) {
  TempDir dir;
  write_plain(dir.path() / "file", "mine");
  try {
    prepare_output_dir(dir.path() / "file" / "run", false);
    FAIL() << "expected Error";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::BadInput);
    EXPECT_NE(std::string(e.what()).find("--out: "), std::string::npos) << e.what();
  }
  EXPECT_EQ(read_all(dir.path() / "file"), "mine");
}
