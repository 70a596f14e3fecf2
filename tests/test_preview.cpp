// The preview renderer: what a known scene looks like (pixels), the files `--preview`
// writes (PNG signature, the contact sheet's size) and its command-line checks.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "drape/error.hpp"
#include "drape/scene.hpp"
#include "drape/scene_io.hpp"
#include "drape/simulation.hpp"
#include "preview/contact_sheet.hpp"
#include "preview/png_file.hpp"
#include "preview/preview_writer.hpp"
#include "preview/renderer.hpp"
#include "preview/text_label.hpp"

namespace drape::preview {
namespace {

namespace fs = std::filesystem;

int brightness(Rgb c) { return c[0] + c[1] + c[2]; }

Scene one_sphere_scene() {
  Scene scene;
  scene.time.dt = 0.01;
  scene.time.steps = 2;
  ParticleGroup g;
  g.positions = {{0, 0, 0}};
  g.mass = 1.0;
  g.radius = 1.0;
  scene.particles.push_back(g);
  return scene;
}

ParticleSnapshot frame_of(const Scene& scene) {
  ParticleSnapshot f;
  f.ids = {0};
  f.positions = scene.particles[0].positions;
  f.velocities = {{0, 0, 0}};
  f.radii = {scene.particles[0].radius};
  return f;
}

fs::path fresh_dir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("drape_test_preview_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

bool has_png_signature(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  char head[8] = {};
  in.read(head, 8);
  return in && std::string(head, 8) == std::string("\x89PNG\r\n\x1a\n", 8);
}

TEST(PreviewRenderer, SphereInFrontOfTheCameraIsLitInTheCentreWithBackgroundCorners) {
  const Scene scene = one_sphere_scene();
  const Renderer renderer(scene, 160, 120);
  const Image image = renderer.render(frame_of(scene));
  ASSERT_EQ(image.width, 160);
  ASSERT_EQ(image.height, 120);
  const Rgb centre = image.at(80, 60);
  EXPECT_NE(centre, kBackground);
  EXPECT_GT(brightness(centre), 0.4 * brightness({232, 120, 40}));  // lit, not the ambient floor of the shading
  for (auto [x, y] : {std::pair{0, 0}, {159, 0}, {0, 119}, {159, 119}}) EXPECT_EQ(image.at(x, y), kBackground) << x << "," << y;
  // Lambert: the side facing the light (up and to the left) is brighter than the other.
  EXPECT_GT(brightness(image.at(70, 45)), brightness(image.at(90, 75)));
}

TEST(PreviewRenderer, FloorIsDrawnBelowAndHiddenBehindTheSphere) {
  Scene scene = one_sphere_scene();
  scene.particles[0].positions = {{0, 1, 0}};
  scene.planes.push_back(Plane{{0, 0, 0}, {0, 1, 0}, 0.0, 0.0});
  const Renderer renderer(scene, 160, 120);
  const Image image = renderer.render(frame_of(scene));
  EXPECT_NE(image.at(80, 118), kBackground);  // the floor in front, below
  const Rgb centre = image.at(80, 60);
  EXPECT_GT(centre[0], centre[2]);  // the orange sphere, not the grey floor behind it
}

TEST(PreviewRenderer, ClothTrianglesAreShaded) {
  Scene scene = one_sphere_scene();
  ParticleSnapshot f = frame_of(scene);
  f.ids = {0, 1, 2};
  f.positions = {{-1, -1, 0}, {1, -1, 0}, {0, 1, 0}};
  f.velocities.assign(3, {0, 0, 0});
  f.radii.assign(3, 0.0);
  f.triangles = {{0, 1, 2}};
  const Image image = Renderer(scene, 160, 120).render(f);
  const Rgb centre = image.at(80, 60);
  EXPECT_NE(centre, kBackground);
  EXPECT_GT(centre[2], centre[0]);  // cloth blue
}

TEST(PreviewFiles, FramesAndContactSheetArePngsOfTheRightSize) {
  const fs::path dir = fresh_dir("files");
  const Scene scene = one_sphere_scene();
  PreviewOptions options;
  options.width = 64;
  options.height = 48;
  options.trail_length = 3;
  PreviewWriter writer(dir, scene, options);
  for (std::int64_t i = 0; i < 4; ++i) writer.write(frame_of(scene), {i, i, 0.01 * static_cast<double>(i)});
  writer.finish();
  EXPECT_TRUE(has_png_signature(dir / "preview_000000.png"));
  EXPECT_TRUE(has_png_signature(dir / "preview_000003.png"));
  ASSERT_TRUE(has_png_signature(dir / "preview.png"));
  const Image sheet = read_png(dir / "preview.png");
  EXPECT_EQ(sheet.width, 3 * 32);
  EXPECT_EQ(sheet.height, 3 * 24);
  const Image frame = read_png(dir / "preview_000002.png");
  EXPECT_EQ(frame.width, 64);
  EXPECT_EQ(frame.at(32, 24), Renderer(scene, 64, 48).render(frame_of(scene)).at(32, 24));
  fs::remove_all(dir);
}

TEST(PreviewFiles, ContactSheetFramesSpreadEvenlyWithFirstAndLast) {
  EXPECT_EQ(contact_sheet_frames(9), (std::vector<std::int64_t>{0, 1, 2, 3, 4, 5, 6, 7, 8}));
  EXPECT_EQ(contact_sheet_frames(76), (std::vector<std::int64_t>{0, 9, 19, 28, 38, 47, 56, 66, 75}));
  EXPECT_EQ(contact_sheet_frames(1), std::vector<std::int64_t>(9, 0));
}

TEST(PreviewFiles, SizeOptionIsParsedOrRefused) {
  EXPECT_EQ(parse_preview_size("640x480"), (std::pair{640, 480}));
  for (const char* bad : {"640", "x480", "640x", "10x10", "640x480x3", "-5x10", "99999x100", ""})
    EXPECT_THROW(parse_preview_size(bad), SceneError) << bad;
}

// A ball thrown sideways out of the initial picture, beside one that stays put.
Scene thrown_ball_scene() {
  Scene scene;
  scene.time.dt = 0.01;
  scene.time.steps = 100;
  ParticleGroup g;
  g.positions = {{0, 0, 0}, {0, 1, 0}};
  g.velocities = {{0, 0, 0}, {4, 3, -1}};
  g.mass = 1.0;
  g.radius = 0.05;
  scene.particles.push_back(g);
  scene.springs.clear();
  return scene;
}

bool inside(const Camera& camera, const Vec3& p) {
  const Projected q = camera.project(p);
  return q.depth > camera.near && q.x >= 0 && q.x < camera.width && q.y >= 0 && q.y < camera.height;
}

TEST(PreviewCamera, FramesEveryParticleOfEveryFrameOfTheRun) {
  const fs::path dir = fresh_dir("whole_run");
  const Scene scene = thrown_ball_scene();
  RunOptions run;
  run.backend = BackendKind::Cpu;
  Simulation sim(scene, run);
  PreviewOptions options;
  options.width = 80;
  options.height = 60;
  PreviewWriter writer(dir, scene, options);
  std::vector<ParticleSnapshot> frames;
  for (std::int64_t index = 0;; ++index) {
    frames.push_back(sim.particles());
    writer.write(frames.back(), {index, sim.step_index(), sim.time()});
    if (sim.done()) break;
    for (int k = 0; k < 10 && !sim.done(); ++k) sim.advance();
  }
  writer.finish();
  ASSERT_GE(frames.size(), 10u);

  // The scene's initial picture loses the thrown ball: the test means something.
  const Camera initial = Renderer(scene, options.width, options.height).camera();
  bool some_outside = false;
  for (const auto& f : frames)
    for (const Vec3& p : f.positions) some_outside = some_outside || !inside(initial, p);
  EXPECT_TRUE(some_outside);

  for (std::size_t k = 0; k < frames.size(); ++k)
    for (std::size_t i = 0; i < frames[k].positions.size(); ++i)
      EXPECT_TRUE(inside(writer.camera(), frames[k].positions[i])) << "frame " << k << ", particle " << i;
  EXPECT_TRUE(fs::exists(dir / preview_frame_name(static_cast<std::int64_t>(frames.size()) - 1)));
  EXPECT_FALSE(fs::exists(dir / "preview.spool"));  // removed once rendered
  fs::remove_all(dir);
}

// An emitter's path is framed until the run ends or the path enters what it may land in:
// scenes/mesh_bowl.json pours 1000-s-lifetime particles from 1 m into a 0.3 m bowl, and its
// picture was once blank (framed for 1000 s of falling: 5·10^6 m). Every particle of the
// run stays in the bowl, so the framing must hold the nozzle and the bowl and little more.
TEST(PreviewCamera, AnEmittersPathEndsInTheMeshBelowItAndWithTheRun) {
  const Scene bowl = load_scene_file(std::filesystem::path(DRAPE_SOURCE_DIR) / "scenes" / "mesh_bowl.json");
  ASSERT_EQ(bowl.emitters.size(), 1u);
  ASSERT_GT(bowl.emitters[0].lifetime, 100.0);
  const Bounds framed = initial_bounds(bowl);
  EXPECT_LT(framed.max[1] - framed.min[1], 2.0) << framed.min[1] << " .. " << framed.max[1];
  EXPECT_LE(framed.min[1], 0.0) << "the bowl's bottom is in the picture";
  EXPECT_GE(framed.max[1], bowl.emitters[0].position[1]) << "the nozzle is in the picture";
  // Without the bowl the path falls for the run's 1.2 s, not the particles' lifetime.
  Scene open_air = bowl;
  open_air.meshes.clear();
  const Bounds fall = initial_bounds(open_air);
  const double run = *bowl.time.duration, v = bowl.emitters[0].speed, g = 9.81;
  EXPECT_NEAR(bowl.emitters[0].position[1] - fall.min[1], v * run + 0.5 * g * run * run, 0.5 + 0.3 * v * run);
}

std::vector<Image> plain_frames(int width, int height) { return std::vector<Image>(9, Image(width, height, kBackground)); }

TEST(PreviewContactSheet, EachPanelGetsItsTimeLabelAndNothingElseChanges) {
  const int w = 320, h = 240;  // cells of 160 x 120
  const Image bare = contact_sheet(plain_frames(w, h));
  std::vector<std::string> labels;
  for (int k = 0; k < 9; ++k) labels.push_back(time_label(0.125 * k));
  const Image labelled = contact_sheet(plain_frames(w, h), labels);
  const int cw = w / 2, ch = h / 2, scale = std::max(1, ch / 100);
  for (int k = 0; k < 9; ++k) {
    // The label's box: in the cell's top-left corner, 2 * scale in.
    const int x0 = (k % 3) * cw + 2 * scale, y0 = (k / 3) * ch + 2 * scale;
    const int x1 = std::min(x0 + label_width(labels[static_cast<std::size_t>(k)], scale), (k % 3 + 1) * cw);
    const int y1 = y0 + label_height(scale);
    int differing = 0;
    for (int y = y0; y < y1; ++y)
      for (int x = x0; x < x1; ++x) differing += labelled.at(x, y) != bare.at(x, y);
    EXPECT_EQ(differing, (x1 - x0) * (y1 - y0)) << "panel " << k;  // box and ink both differ from the background
    // Outside the label, the panel is untouched.
    EXPECT_EQ(labelled.at((k % 3 + 1) * cw - 1, (k / 3 + 1) * ch - 1), bare.at((k % 3 + 1) * cw - 1, (k / 3 + 1) * ch - 1));
    EXPECT_EQ(labelled.at(x0, y1 + 1), bare.at(x0, y1 + 1));
  }
  // Different times draw differently (the glyphs are distinct).
  Image a(64, 16, kBackground), b(64, 16, kBackground);
  draw_label(a, 0, 0, time_label(0.1), 1);
  draw_label(b, 0, 0, time_label(0.2), 1);
  EXPECT_NE(a.rgb, b.rgb);
}

TEST(PreviewContactSheet, TimeLabelsUseOnlyCharactersTheFontHas) {
  EXPECT_EQ(time_label(0.25), "t = 0.25 s");
  const std::string font = kLabelCharacters;
  for (double t : {0.0, 1e-5, 0.0125, 1.5, 2.0 / 3.0, 1234.5, 1e7, -3.0})
    for (const char c : time_label(t)) EXPECT_NE(font.find(c), std::string::npos) << time_label(t);
}

// ---- through the command line ------------------------------------------------------

int run_shell(const std::string& command) {
  const int status = std::system(command.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

TEST(PreviewCli, RunWithPreviewWritesFramesAndContactSheet) {
  const fs::path dir = fresh_dir("cli");
  const int rc = run_shell(std::string(DRAPE_CLI_PATH) + " run --steps 30 --format none --quiet --preview --trails 4 " +
                           "--preview-size 96x64 --overwrite --out " + (dir / "out").string());
  ASSERT_EQ(rc, 0);
  EXPECT_TRUE(has_png_signature(dir / "out" / "preview_000000.png"));
  const Image sheet = read_png(dir / "out" / "preview.png");
  EXPECT_EQ(sheet.width, 3 * 48);
  EXPECT_EQ(sheet.height, 3 * 32);
  fs::remove_all(dir);
}

TEST(PreviewCli, VideoWithoutFfmpegIsRefusedBeforeTheRun) {
  const fs::path dir = fresh_dir("video");
  // An empty PATH: no ffmpeg to be found.
  const int rc = run_shell("PATH=" + dir.string() + " " + DRAPE_CLI_PATH + " run --steps 5 --quiet --video --out " +
                           (dir / "out").string() + " 2>" + (dir / "err.txt").string());
  EXPECT_EQ(rc, 2);
  EXPECT_FALSE(fs::exists(dir / "out"));  // refused before anything was written
  std::ifstream err(dir / "err.txt");
  const std::string text((std::istreambuf_iterator<char>(err)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("ffmpeg"), std::string::npos) << text;
  EXPECT_EQ(run_shell(std::string(DRAPE_CLI_PATH) + " run --steps 5 --quiet --preview --preview-size 5x5 --out " +
                      (dir / "out").string() + " 2>/dev/null"),
            2);
  fs::remove_all(dir);
}

// The --video plumbing, with a stand-in ffmpeg that writes its output argument (the
// real encoder is not a test dependency).
TEST(PreviewCli, VideoRunsFfmpegAndRenamesItsOutputIntoPlace) {
  const fs::path dir = fresh_dir("fake_ffmpeg");
  fs::create_directories(dir / "bin");
  {
    std::ofstream script(dir / "bin" / "ffmpeg");
    script << "#!/bin/sh\nfor last; do :; done\necho \"$@\" > \"$last\"\n";
  }
  fs::permissions(dir / "bin" / "ffmpeg", fs::perms::owner_all);
  const int rc = run_shell("PATH=" + (dir / "bin").string() + ":/usr/bin:/bin " + DRAPE_CLI_PATH +
                           " run --steps 10 --format none --quiet --video --preview-size 32x32 --out " +
                           (dir / "out").string());
  ASSERT_EQ(rc, 0);
  std::ifstream video(dir / "out" / "preview.mp4");
  const std::string args((std::istreambuf_iterator<char>(video)), std::istreambuf_iterator<char>());
  EXPECT_NE(args.find("preview_%06d.png"), std::string::npos) << args;
  EXPECT_TRUE(fs::exists(dir / "out" / "preview.png"));
  for (const auto& entry : fs::directory_iterator(dir / "out"))
    EXPECT_EQ(entry.path().filename().string().find(".tmp-"), std::string::npos) << entry.path();
  fs::remove_all(dir);
}

}  // namespace
}  // namespace drape::preview
