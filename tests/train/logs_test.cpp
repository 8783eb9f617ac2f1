#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "core/atomic_file.h"
#include "core/build_features.h"
#include "core/error.h"
#include "support/test_support.h"
#include "synthetic.h"
#include "train/batch_loader.h"
#include "train/curves.h"
#include "train/scalar_table.h"
#include "train/schedule.h"
#include "train/tensorboard.h"

namespace lidarpr::train {
namespace {

using lidarpr::testing::TempDir;
using ::testing::HasSubstr;

// An independent decoder: Python parses the TFRecord framing, verifies both masked
// CRC32C of every record with its own bitwise CRC, and decodes the Event protobuf fields.
constexpr const char* kDecoder = R"PY(
import struct, sys
def crc32c(data):
    crc = 0xFFFFFFFF
    for b in data:
        crc ^= b
        for _ in range(8):
            crc = (crc >> 1) ^ 0x82F63B78 if crc & 1 else crc >> 1
    return crc ^ 0xFFFFFFFF
def masked(data):
    c = crc32c(data)
    return ((((c >> 15) | (c << 17)) & 0xFFFFFFFF) + 0xa282ead8) & 0xFFFFFFFF
def varint(buf, i):
    shift = value = 0
    while True:
        b = buf[i]; i += 1
        value |= (b & 0x7F) << shift; shift += 7
        if not b & 0x80: return value, i
def fields(buf):
    i = 0
    while i < len(buf):
        key, i = varint(buf, i)
        f, w = key >> 3, key & 7
        if w == 0: v, i = varint(buf, i)
        elif w == 1: v = buf[i:i+8]; i += 8
        elif w == 5: v = buf[i:i+4]; i += 4
        elif w == 2:
            n, i = varint(buf, i); v = buf[i:i+n]; i += n
        else: raise SystemExit("bad wire type %d" % w)
        yield f, w, v
data = open(sys.argv[1], "rb").read()
i = 0
while i < len(data):
    header = data[i:i+8]
    (length,) = struct.unpack("<Q", header)
    (hcrc,) = struct.unpack("<I", data[i+8:i+12])
    assert hcrc == masked(header), "length crc"
    payload = data[i+12:i+12+length]
    (pcrc,) = struct.unpack("<I", data[i+12+length:i+16+length])
    assert pcrc == masked(payload), "payload crc"
    i += 16 + length
    step = 0; out = []
    for f, w, v in fields(payload):
        if f == 1: assert w == 1; struct.unpack("<d", v)
        elif f == 2: step = v
        elif f == 3: out.append("version %s" % v.decode())
        elif f == 5:
            for sf, sw, sv in fields(v):
                tag = None; val = None
                for vf, vw, vv in fields(sv):
                    if vf == 1: tag = vv.decode()
                    if vf == 2: (val,) = struct.unpack("<f", vv)
                out.append("%s %d %.6g" % (tag, step, val))
    for line in out: print(line)
)PY";

TEST(EventWriter, RecordsDecodeWithAnIndependentDecoder) {
  if (!lidarpr::testing::python_has("struct")) LIDARPR_SKIP() << "no Python";
  TempDir dir;
  std::filesystem::path path;
  {
    EventWriter writer(dir / "tb");
    path = writer.path();
    EXPECT_THAT(path.filename().string(), HasSubstr("events.out.tfevents."));
    writer.add_scalar("train/loss", 1, 0.5);
    writer.add_scalar("train/loss", 2, 0.25);
    writer.add_scalar("val/recall@1", 300, 0.875);
  }
  const auto script = dir.write("decode.py", kDecoder);
  const auto result = lidarpr::testing::run_command(lidarpr::testing::python_binary() + " " +
                                                    script.string() + " " + path.string());
  ASSERT_EQ(result.exit_code, 0) << result.output;
  EXPECT_EQ(result.output,
            "version brain.Event:2\ntrain/loss 1 0.5\ntrain/loss 2 0.25\nval/recall@1 300 0.875\n");
  // A second writer in the same folder gets its own file.
  EventWriter second(dir / "tb");
  EXPECT_NE(second.path(), path);
}

TEST(ScalarTable, CsvRoundTripAndTruncation) {
  ScalarTable table({"step", "loss"});
  table.add_row({1, 0.5});
  table.add_row({2, std::nan("")});
  table.add_row({3, 1.0 / 3.0});
  const std::string csv = table.to_csv();
  EXPECT_EQ(csv, "step,loss\n1,0.5\n2,nan\n3,0.333333333\n");
  ScalarTable back = ScalarTable::from_csv(csv, {"step", "loss"}, "steps.csv");
  ASSERT_EQ(back.size(), 3u);
  EXPECT_TRUE(std::isnan(back.rows()[1][1]));
  back.drop_rows_after("step", 2);
  EXPECT_EQ(back.column("step"), (std::vector<double>{1, 2}));
  try {
    ScalarTable::from_csv("step,los\n", {"step", "loss"}, "steps.csv");
    FAIL();
  } catch (const Error& error) {
    EXPECT_THAT(error.what(), HasSubstr("steps.csv:1: header 'step,los' differs"));
  }
  try {
    ScalarTable::from_csv("step,loss\n1,x\n", {"step", "loss"}, "steps.csv");
    FAIL();
  } catch (const Error& error) {
    EXPECT_THAT(error.what(), HasSubstr("steps.csv:2: 'x' is not a number"));
  }
}

TEST(Curves, WritesAPng) {
  if (!build::kWithOpenCv) LIDARPR_SKIP() << "built without OpenCV: curves.png is not drawn";
  TempDir dir;
  std::vector<double> x, y;
  for (int i = 0; i < 50; ++i) {
    x.push_back(i);
    y.push_back(1.0 / (1 + i));
  }
  write_curves_png(dir / "curves.png",
                   {{"loss", {{"step", x, y}, {"avg", x, moving_average(y, 5)}}, "step", "loss"},
                    {"recall", {{"R@1", {0}, {0.5}}}, "epoch", "Recall@1"}});
  const std::string png = read_file(dir / "curves.png");
  ASSERT_GT(png.size(), 1000u);
  EXPECT_EQ(png.substr(1, 3), "PNG");
  EXPECT_DOUBLE_EQ(moving_average({1, 2, 3, 4}, 2)[3], 3.5);
}

TEST(Schedule, WarmupCosineStep) {
  ScheduleConfig config;
  EXPECT_DOUBLE_EQ(lr_factor(config, 10, 100, 0), 1.0);
  config.warmup_steps = 10;
  EXPECT_DOUBLE_EQ(lr_factor(config, 0, 100, 0), 0.1);
  EXPECT_DOUBLE_EQ(lr_factor(config, 9, 100, 0), 1.0);
  config.type = ScheduleType::kCosine;
  config.min_factor = 0.1;
  EXPECT_NEAR(lr_factor(config, 10, 100, 0), 1.0, 1e-12);
  EXPECT_NEAR(lr_factor(config, 99, 100, 0), 0.1, 1e-12);
  EXPECT_NEAR(lr_factor(config, 10 + 89 / 2.0, 100, 0), 0.55, 0.02);
  config.type = ScheduleType::kStep;
  config.warmup_steps = 0;
  config.step_epochs = 3;
  config.gamma = 0.5;
  EXPECT_DOUBLE_EQ(lr_factor(config, 0, 100, 2), 1.0);
  EXPECT_DOUBLE_EQ(lr_factor(config, 0, 100, 3), 0.5);
  EXPECT_DOUBLE_EQ(lr_factor(config, 0, 100, 7), 0.25);
}

class FailingSource : public FrameSource {
 public:
  std::size_t size() const override { return 10; }
  ImageShape shape() const override { return {1, 2, 2}; }
  void read(std::size_t index, double, float* out) const override {
    if (index == 7) fail("cache record of frame 7 is corrupt");
    for (int i = 0; i < 4; ++i) out[i] = static_cast<float>(index);
  }
};

TEST(BatchLoader, DeliversBatchesInOrderAndPropagatesErrors) {
  const auto frames = testing::loop_frames(1, 40, 10.0);
  testing::BlobSource source(frames, {2, 8, 16}, 1);
  std::vector<std::vector<ImageRequest>> batches;
  for (std::size_t b = 0; b < 10; ++b)
    batches.push_back({{b * 4, 0.0, {}}, {b * 4 + 1, M_PI, {}}, {b * 4 + 2, 0.0, {}}});
  BatchLoader loader(source, batches, 2, 3, 2);
  std::vector<float> expected(source.shape().elements());
  for (std::size_t b = 2; b < 10; ++b) {
    auto batch = loader.next();
    ASSERT_TRUE(batch.has_value());
    EXPECT_EQ(batch->index, b);
    ASSERT_EQ(batch->count, 3u);
    source.read(b * 4 + 1, M_PI, expected.data());
    EXPECT_TRUE(std::equal(expected.begin(), expected.end(),
                           batch->pixels.begin() + static_cast<std::ptrdiff_t>(expected.size())));
  }
  EXPECT_FALSE(loader.next().has_value());
  EXPECT_GE(loader.wait_seconds(), 0.0);

  FailingSource failing;
  BatchLoader bad(failing, frame_batches({0, 1, 2, 3, 4, 5, 6, 7, 8, 9}, 4), 0, 2, 4);
  EXPECT_TRUE(bad.next().has_value());
  try {
    while (bad.next()) {
    }
    FAIL() << "expected the worker's error";
  } catch (const Error& error) {
    EXPECT_THAT(error.what(), HasSubstr("frame 7 is corrupt"));
  }
}

TEST(BatchLoader, StopsCleanlyWithBatchesPending) {
  const auto frames = testing::loop_frames(1, 40, 10.0);
  testing::BlobSource source(frames, {1, 8, 8}, 1);
  std::vector<std::size_t> all(40);
  for (std::size_t i = 0; i < 40; ++i) all[i] = i;
  {
    BatchLoader loader(source, frame_batches(all, 2), 0, 2, 3);
    ASSERT_TRUE(loader.next().has_value());
  }  // destructor joins without deadlock
  // Bounded prefetch: far fewer than 40 frames were read.
  EXPECT_LT(source.reads_.load(), 20u);
}

}  // namespace
}  // namespace lidarpr::train
