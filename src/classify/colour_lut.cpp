#include "markerservo/classify/colour_lut.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <map>
#include <mutex>

#include "markerservo/classify/hsv.hpp"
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
  const std::string key = key_of(colours_);
  const std::lock_guard lock(mutex);
  table_ = cache[key];
  if (!table_) {
    table_ = std::make_shared<const std::vector<std::uint8_t>>(build_lut_table(colours_));
    cache[key] = table_;
  }
}

std::uint8_t ColourLut::exact(std::uint8_t b, std::uint8_t g, std::uint8_t r) const {
  return classify_hsv(colours_, bgr_to_hsv(b, g, r));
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
  for (int j = 0; j < rows; ++j) {
    const std::uint8_t* src = bgr.ptr<std::uint8_t>(r.y + j * step) + 3 * r.x;
    std::uint8_t* dst = classes.ptr<std::uint8_t>(j);
    const int stride = 3 * step;
    for (int i = 0; i < cols; ++i, src += stride) {
      dst[i] = static_cast<std::uint8_t>(table[cell(src[0], src[1], src[2])] & ~kMixed);
    }
  }
}

}  // namespace markerservo
