#include "formats/exr_io.h"

#include <ImfChannelList.h>
#include <ImfDoubleAttribute.h>
#include <ImfFloatVectorAttribute.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <ImfIntAttribute.h>
#include <ImfOutputFile.h>
#include <ImfStandardAttributes.h>
#include <ImfStringAttribute.h>
#include <ImfStringVectorAttribute.h>
#include <ImfThreading.h>
#include <Imath/half.h>

#include <cmath>
#include <exception>

#include "common/atomic_file.h"
#include "common/error.h"
#include "common/parallel_for.h"

namespace dh {

namespace {
constexpr const char* kNormalSpace = "camera: x right, y up, z towards the camera (unit vectors)";
constexpr const char* kZMeaning = "Euclidean distance from the camera centre, mm; +inf where nothing was hit";
constexpr const char* kRgba[4] = {"R", "G", "B", "A"};
constexpr const char* kNormal[3] = {"N.X", "N.Y", "N.Z"};

Imf::Compression imf_compression(ExrCompression c) {
  switch (c) {
    case ExrCompression::None: return Imf::NO_COMPRESSION;
    case ExrCompression::Zip: return Imf::ZIP_COMPRESSION;
    case ExrCompression::Piz: return Imf::PIZ_COMPRESSION;
    case ExrCompression::Dwaa: return Imf::DWAA_COMPRESSION;
  }
  return Imf::ZIP_COMPRESSION;
}
}  // namespace

ExrCompression parse_exr_compression(const std::string& name) {
  if (name == "none") return ExrCompression::None;
  if (name == "zip") return ExrCompression::Zip;
  if (name == "piz") return ExrCompression::Piz;
  if (name == "dwaa") return ExrCompression::Dwaa;
  throw Error("EXR compression '" + name + "': expected none, zip, piz or dwaa");
}

void set_exr_thread_count(int threads) {
  // OpenEXR counts the workers beside the calling thread: 0 there means "compress on the caller".
  Imf::setGlobalThreadCount(resolve_thread_count(threads) - 1);
}

void write_exr(const std::filesystem::path& path, const ExrFrame& f, const ExrWriteOptions& options) {
  const size_t n = size_t(f.width) * size_t(f.height);
  if (f.width <= 0 || f.height <= 0 || f.rgba.size() != 4 * n || (!f.depth.empty() && f.depth.size() != n) ||
      (!f.normal.empty() && f.normal.size() != 3 * n))
    throw file_error(path.string(), "", "EXR frame with inconsistent sizes (programming error)");

  // Half-float planes, one per channel, so the slices are simple (stride = one element).
  std::vector<std::vector<Imath::half>> halves(f.normal.empty() ? 4 : 7, std::vector<Imath::half>(n));
  for (size_t i = 0; i < n; ++i) {
    for (int c = 0; c < 4; ++c) halves[c][i] = Imath::half(f.rgba[4 * i + c]);
    if (!f.normal.empty())
      for (int c = 0; c < 3; ++c) halves[4 + c][i] = Imath::half(f.normal[3 * i + c]);
  }

  Imf::Header header(f.width, f.height);
  header.compression() = imf_compression(options.compression);
  Imf::FrameBuffer fb;
  for (int c = 0; c < 4; ++c) {
    header.channels().insert(kRgba[c], Imf::Channel(Imf::HALF));
    fb.insert(kRgba[c], Imf::Slice(Imf::HALF, reinterpret_cast<char*>(halves[c].data()), sizeof(Imath::half),
                                   sizeof(Imath::half) * f.width));
  }
  if (!f.depth.empty()) {
    header.channels().insert("Z", Imf::Channel(Imf::FLOAT));
    fb.insert("Z", Imf::Slice(Imf::FLOAT, const_cast<char*>(reinterpret_cast<const char*>(f.depth.data())),
                              sizeof(float), sizeof(float) * f.width));
    header.insert("zMeaning", Imf::StringAttribute(kZMeaning));
  }
  if (!f.normal.empty()) {
    for (int c = 0; c < 3; ++c) {
      header.channels().insert(kNormal[c], Imf::Channel(Imf::HALF));
      fb.insert(kNormal[c], Imf::Slice(Imf::HALF, reinterpret_cast<char*>(halves[4 + c].data()),
                                       sizeof(Imath::half), sizeof(Imath::half) * f.width));
    }
    header.insert("normalSpace", Imf::StringAttribute(kNormalSpace));
  }
  header.insert("frameIndex", Imf::IntAttribute(f.frame_index));
  header.insert("time", Imf::DoubleAttribute(f.time));
  header.insert("coefficients", Imf::FloatVectorAttribute(f.coefficients));
  if (!f.coefficient_names.empty())
    header.insert("coefficientNames", Imf::StringVectorAttribute(f.coefficient_names));
  if (!f.phoneme.empty()) header.insert("phoneme", Imf::StringAttribute(f.phoneme));
  if (f.fps > 0) {
    // Integer rates exactly (120/1), others (29.97) to 1/1000.
    const bool integer = std::abs(f.fps - std::round(f.fps)) < 1e-9;
    Imf::addFramesPerSecond(header, integer ? Imf::Rational(static_cast<int>(std::lround(f.fps)), 1)
                                            : Imf::Rational(static_cast<int>(std::lround(f.fps * 1000.0)), 1000));
  }

  AtomicFile out(path);
  try {
    Imf::OutputFile file(out.temp_path().c_str(), header);
    file.setFrameBuffer(fb);
    file.writePixels(f.height);
  } catch (const std::exception& e) {
    throw file_error(path.string(), "", std::string("cannot write EXR: ") + e.what());
  }
  out.commit();
}

ExrFrame read_exr(const std::filesystem::path& path) {
  ExrFrame f;
  try {
    Imf::InputFile file(path.c_str());
    const Imf::Header& header = file.header();
    const Imath::Box2i dw = header.dataWindow();
    f.width = dw.max.x - dw.min.x + 1;
    f.height = dw.max.y - dw.min.y + 1;
    const size_t n = size_t(f.width) * size_t(f.height);
    for (auto it = header.channels().begin(); it != header.channels().end(); ++it) f.channels.push_back(it.name());
    auto has = [&](const char* name) { return header.channels().findChannel(name) != nullptr; };

    // Read every plane as float (the library converts half); missing RGBA channels read as 0 (A as 1).
    std::vector<std::vector<float>> planes(8, std::vector<float>(n, 0.0f));
    Imf::FrameBuffer fb;
    const char* names[8] = {"R", "G", "B", "A", "Z", "N.X", "N.Y", "N.Z"};
    // The slice origin is offset so that pixel (dw.min) lands at element 0.
    const long offset = -(long(dw.min.x) + long(dw.min.y) * f.width);
    for (int c = 0; c < 8; ++c)
      fb.insert(names[c], Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(planes[c].data() + offset), sizeof(float),
                                     sizeof(float) * f.width, 1, 1, c == 3 ? 1.0 : 0.0));
    file.setFrameBuffer(fb);
    file.readPixels(dw.min.y, dw.max.y);
    f.rgba.resize(4 * n);
    for (size_t i = 0; i < n; ++i)
      for (int c = 0; c < 4; ++c) f.rgba[4 * i + c] = planes[c][i];
    if (has("Z")) f.depth = planes[4];
    if (has("N.X") && has("N.Y") && has("N.Z")) {
      f.normal.resize(3 * n);
      for (size_t i = 0; i < n; ++i)
        for (int c = 0; c < 3; ++c) f.normal[3 * i + c] = planes[5 + c][i];
    }
    if (auto* a = header.findTypedAttribute<Imf::IntAttribute>("frameIndex")) f.frame_index = a->value();
    if (auto* a = header.findTypedAttribute<Imf::DoubleAttribute>("time")) f.time = a->value();
    if (auto* a = header.findTypedAttribute<Imf::FloatVectorAttribute>("coefficients")) f.coefficients = a->value();
    if (auto* a = header.findTypedAttribute<Imf::StringVectorAttribute>("coefficientNames"))
      f.coefficient_names = a->value();
    if (auto* a = header.findTypedAttribute<Imf::StringAttribute>("phoneme")) f.phoneme = a->value();
    if (Imf::hasFramesPerSecond(header)) {
      const Imf::Rational r = Imf::framesPerSecond(header);
      f.fps = r.d ? double(r.n) / double(r.d) : 0.0;
    }
  } catch (const dh::Error&) {
    throw;
  } catch (const std::exception& e) {
    throw file_error(path.string(), "", std::string("cannot read EXR: ") + e.what());
  }
  return f;
}

}  // namespace dh
