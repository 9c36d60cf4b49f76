#include "markerservo/classify/colour_lut.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <mutex>

#include "markerservo/classify/hsv.hpp"
#include "markerservo/core/colour.hpp"
#include "markerservo/core/error.hpp"

namespace markerservo {
namespace {

std::uint8_t classify_hsv(const std::vector<Colour>& colours, const Hsv8& hsv) {
  for (std::size_t i = 0; i < colours.size(); ++i) {
    if (colours[i].hsv.contains(hsv.h, hsv.s, hsv.v)) return static_cast<std::uint8_t>(i + 1);
  }
  return 0;
}

std::string key_of(const std::vector<Colour>& colours) {
  std::string key;
  for (const Colour& c : colours) {
    key += fmt::format("{},{},{},{},{},{};", c.hsv.h_lo, c.hsv.h_hi, c.hsv.s_lo, c.hsv.s_hi,
                       c.hsv.v_lo, c.hsv.v_hi);
  }
  return key;
}

/// Linear light to the nearest sRGB 8-bit value (rounded in the encoded scale, as an
/// encoder does): the number of the 255 midpoints between neighbouring levels below it.
std::uint8_t encode_srgb(float linear) {
  static const std::array<float, 255> midpoints = [] {
    std::array<float, 255> m{};
    for (std::size_t y = 0; y < m.size(); ++y) {
      const double e = (static_cast<double>(y) + 0.5) / 255.0;
      m[y] = static_cast<float>(e <= 0.04045 ? e / 12.92 : std::pow((e + 0.055) / 1.055, 2.4));
    }
    return m;
  }();
  return static_cast<std::uint8_t>(std::upper_bound(midpoints.begin(), midpoints.end(), linear) -
                                   midpoints.begin());
}

}  // namespace

std::vector<std::uint8_t> build_lut_table(const std::vector<Colour>& colours) {
  constexpr int n = 1 << ColourLut::kBits;
  constexpr int span = 1 << ColourLut::kShift;  // colour levels per cell and channel
  std::vector<std::uint8_t> table(std::size_t{1} << (3 * ColourLut::kBits));
  std::array<int, 128> votes{};
  for (int cb = 0; cb < n; ++cb) {
    for (int cg = 0; cg < n; ++cg) {
      for (int cr = 0; cr < n; ++cr) {
        votes.fill(0);
        int first = -1;
        bool uniform = true;
        for (int b = cb * span; b < (cb + 1) * span; ++b) {
          for (int g = cg * span; g < (cg + 1) * span; ++g) {
            for (int r = cr * span; r < (cr + 1) * span; ++r) {
              const int c = classify_hsv(
                  colours, bgr_to_hsv(static_cast<std::uint8_t>(b), static_cast<std::uint8_t>(g),
                                      static_cast<std::uint8_t>(r)));
              if (first < 0) first = c;
              uniform = uniform && c == first;
              ++votes[static_cast<std::size_t>(c)];
            }
          }
        }
        const auto majority =
            static_cast<std::uint8_t>(std::max_element(votes.begin(), votes.end()) - votes.begin());
        table[ColourLut::cell(static_cast<std::uint8_t>(cb * span),
                              static_cast<std::uint8_t>(cg * span),
                              static_cast<std::uint8_t>(cr * span))] =
            uniform ? majority : static_cast<std::uint8_t>(majority | ColourLut::kMixed);
      }
    }
  }
  return table;
}

ColourLut::ColourLut(const std::vector<Colour>& colours) : colours_(colours) {
  if (colours_.size() > 127) {
    throw Error(
        fmt::format("colours: {} colours defined; at most 127 are allowed", colours_.size()));
  }
  static std::mutex mutex;
  // Tables are kept for the life of the process: a few colour sets at 256 KiB each.
  static std::map<std::string, std::shared_ptr<const std::vector<std::uint8_t>>> cache;
  set_gains({1, 1, 1});
  const std::string key = key_of(colours_);
  const std::lock_guard lock(mutex);
  table_ = cache[key];
  if (!table_) {
    table_ = std::make_shared<const std::vector<std::uint8_t>>(build_lut_table(colours_));
    cache[key] = table_;
  }
}

void ColourLut::set_gains(const std::array<float, 3>& gains_bgr) {
  gains_ = gains_bgr;
  for (std::size_t c = 0; c < 3; ++c) {
    // Cell bits: B the highest, R the lowest, as cell() packs them.
    const int shift = static_cast<int>(2 - c) * kBits;
    for (int x = 0; x < 256; ++x) {
      const auto v = static_cast<std::uint8_t>(x);
      const std::uint8_t y = gains_[c] == 1.0f ? v : encode_srgb(srgb_to_linear(v) * gains_[c]);
      corrected_[c][static_cast<std::size_t>(x)] = y;
      index_[c][static_cast<std::size_t>(x)] = static_cast<std::uint16_t>((y >> kShift) << shift);
    }
  }
}

std::uint8_t ColourLut::exact(std::uint8_t b, std::uint8_t g, std::uint8_t r) const {
  return classify_hsv(colours_, bgr_to_hsv(corrected_[0][b], corrected_[1][g], corrected_[2][r]));
}

std::uint8_t ColourLut::class_of(const std::string& name) const {
  for (std::size_t i = 0; i < colours_.size(); ++i) {
    if (colours_[i].name == name) return static_cast<std::uint8_t>(i + 1);
  }
  return 0;
}

double ColourLut::mixed_fraction() const {
  std::size_t n = 0;
  for (std::uint8_t c : *table_) n += (c & kMixed) != 0 ? 1 : 0;
  return static_cast<double>(n) / static_cast<double>(table_->size());
}

void ColourLut::classify(const cv::Mat& bgr, const cv::Rect& roi, int step,
                         cv::Mat& classes) const {
  CV_Assert(bgr.type() == CV_8UC3 && step >= 1);
  const cv::Rect r = roi & cv::Rect(0, 0, bgr.cols, bgr.rows);
  const int cols = (r.width + step - 1) / step;
  const int rows = (r.height + step - 1) / step;
  classes.create(rows, cols, CV_8U);
  const std::uint8_t* table = table_->data();
  const std::uint16_t* index_b = index_[0].data();
  const std::uint16_t* index_g = index_[1].data();
  const std::uint16_t* index_r = index_[2].data();
  for (int j = 0; j < rows; ++j) {
    const std::uint8_t* src = bgr.ptr<std::uint8_t>(r.y + j * step) + 3 * r.x;
    std::uint8_t* dst = classes.ptr<std::uint8_t>(j);
    const int stride = 3 * step;
    for (int i = 0; i < cols; ++i, src += stride) {
      dst[i] = static_cast<std::uint8_t>(
          table[index_b[src[0]] | index_g[src[1]] | index_r[src[2]]] & ~kMixed);
    }
  }
}

}  // namespace markerservo
