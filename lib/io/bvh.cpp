// bvh.cpp: .bvh parsing (an iterative hierarchy parser over brace-aware tokens, then line-based motion
// rows) and forward kinematics in double precision.
#include "io/bvh.hpp"

#include <cctype>
#include <cmath>
#include <string_view>

#include "base/error.hpp"
#include "base/fsutil.hpp"
#include "io/text_parse.hpp"

namespace skirt::io {
namespace {

struct Token {
  std::string_view s;
  int line;
};

bool iequals(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i) {
    if (std::tolower(static_cast<unsigned char>(a[i])) != std::tolower(static_cast<unsigned char>(b[i]))) return false;
  }
  return true;
}

bool parse_channel(std::string_view s, int& c) {
  static const char* names[] = {"Xposition", "Yposition", "Zposition", "Xrotation", "Yrotation", "Zrotation"};
  for (int i = 0; i < 6; ++i) {
    if (iequals(s, names[i])) {
      c = i;
      return true;
    }
  }
  return false;
}

class BvhParser {
 public:
  BvhParser(const std::string& text, const std::string& where) : text_(text), where_(where) {}

  BvhClip run() {
    LineReader lines(text_);
    std::string_view line;
    std::vector<std::string_view> tok;
    // Tokenise the hierarchy up to MOTION, splitting braces glued to names ("Hips{").
    bool motion = false;
    while (!motion && lines.next(line)) {
      split_blanks(line, tok);
      for (std::string_view t : tok) {
        while (!t.empty()) {
          const size_t b = t.find_first_of("{}");
          if (b != 0) tokens_.push_back({t.substr(0, b), lines.number()});
          if (b == std::string_view::npos) break;
          tokens_.push_back({t.substr(b, 1), lines.number()});
          t.remove_prefix(b + 1);
        }
      }
      if (!tokens_.empty() && tokens_.back().s == "MOTION") motion = true;
    }
    if (!motion) fail(ErrorCode::kFormat, where_ + ": no MOTION section (truncated?)");
    tokens_.pop_back();
    parse_hierarchy();
    parse_motion(lines);
    return std::move(clip_);
  }

 private:
  [[noreturn]] void bad(int line, const std::string& what) const {
    fail(ErrorCode::kFormat, where_ + " line " + std::to_string(line) + ": " + what);
  }
  int line_here() const {
    return pos_ < tokens_.size() ? tokens_[pos_].line : (tokens_.empty() ? 1 : tokens_.back().line);
  }
  std::string_view next(const char* what) {
    if (pos_ >= tokens_.size()) bad(line_here(), std::string("hierarchy ends before ") + what);
    return tokens_[pos_++].s;
  }
  void expect(std::string_view want) {
    const int l = line_here();
    const std::string_view got = next(std::string(want).c_str());
    if (got != want) bad(l, "expected '" + std::string(want) + "', found '" + std::string(got) + "'");
  }
  float number(const char* what) {
    const int l = line_here();
    const std::string_view s = next(what);
    float v;
    if (!parse_number(s, v)) bad(l, std::string(what) + ": '" + std::string(s) + "' is not a number");
    return v;
  }

  void parse_hierarchy() {
    expect("HIERARCHY");
    std::vector<int> open;  // joints whose '}' is pending
    std::vector<bool> has_offset;
    while (pos_ < tokens_.size()) {
      const int l = line_here();
      const std::string_view key = next("a keyword");
      if (key == "ROOT" || key == "JOINT" || key == "End") {
        if (key == "ROOT" && !open.empty()) bad(l, "ROOT inside another joint");
        if (key != "ROOT" && open.empty()) bad(l, std::string(key) + " outside any joint");
        if (!open.empty() && clip_.joints[open.back()].end_site) bad(l, "End Site cannot have children");
        BvhJoint j;
        j.parent = open.empty() ? -1 : open.back();
        if (key == "End") {
          expect("Site");
          j.end_site = true;
          j.name = clip_.joints[j.parent].name + "_End";
        } else {
          const std::string_view name = next("a joint name");
          if (name == "{" || name == "}") bad(l, std::string(key) + " without a name");
          j.name = std::string(name);
        }
        j.channel_offset = clip_.num_channels;
        expect("{");
        open.push_back(static_cast<int>(clip_.joints.size()));
        has_offset.push_back(false);
        clip_.joints.push_back(std::move(j));
      } else if (key == "OFFSET") {
        if (open.empty()) bad(l, "OFFSET outside any joint");
        BvhJoint& j = clip_.joints[open.back()];
        if (has_offset.back()) bad(l, "second OFFSET for '" + j.name + "'");
        for (float& o : j.offset) o = number("OFFSET value");
        has_offset.back() = true;
      } else if (key == "CHANNELS") {
        if (open.empty()) bad(l, "CHANNELS outside any joint");
        BvhJoint& j = clip_.joints[open.back()];
        if (j.end_site) bad(l, "End Site cannot have CHANNELS");
        if (!j.channels.empty()) bad(l, "second CHANNELS for '" + j.name + "'");
        const std::string_view cs = next("the channel count");
        int count;
        if (!parse_number(cs, count) || count < 0 || count > 6) {
          bad(l, "CHANNELS count '" + std::string(cs) + "' is not 0..6");
        }
        for (int k = 0; k < count; ++k) {
          const int lc = line_here();
          const std::string_view cn = next("a channel name");
          int c;
          if (!parse_channel(cn, c)) bad(lc, "unknown channel '" + std::string(cn) + "'");
          j.channels.push_back(c);
        }
        // Channels are numbered in declaration order, which is also the hierarchy's depth-first order.
        j.channel_offset = clip_.num_channels;
        clip_.num_channels += count;
      } else if (key == "}") {
        if (open.empty()) bad(l, "unmatched '}'");
        if (!has_offset.back()) bad(l, "joint '" + clip_.joints[open.back()].name + "' has no OFFSET");
        open.pop_back();
        has_offset.pop_back();
      } else {
        bad(l, "unexpected '" + std::string(key) + "' in HIERARCHY");
      }
    }
    if (!open.empty()) bad(line_here(), "joint '" + clip_.joints[open.back()].name + "' is not closed before MOTION");
    if (clip_.joints.empty()) bad(line_here(), "HIERARCHY has no ROOT");
  }

  // "Frames: N" and "Frame Time: t" lines, then one row of num_channels values per frame.
  void parse_motion(LineReader& lines) {
    std::string_view line;
    std::vector<std::string_view> tok;
    auto header_line = [&](const char* what) {
      do {
        if (!lines.next(line)) fail(ErrorCode::kFormat, where_ + ": MOTION ends before '" + what + "'");
        split_blanks(line, tok);
      } while (tok.empty());
    };
    header_line("Frames:");
    if (tok.size() != 2 || tok[0] != "Frames:" || !parse_number(tok[1], clip_.num_frames) || clip_.num_frames < 0) {
      bad(lines.number(), "expected 'Frames: <count>'");
    }
    header_line("Frame Time:");
    if (tok.size() != 3 || tok[0] != "Frame" || tok[1] != "Time:" || !parse_number(tok[2], clip_.frame_time) ||
        !(clip_.frame_time > 0)) {
      bad(lines.number(), "expected 'Frame Time: <seconds>' with a positive value");
    }
    const size_t nc = static_cast<size_t>(clip_.num_channels);
    // Each value takes at least two characters, so a damaged count cannot reserve more than the text holds.
    if (nc > 0 && static_cast<size_t>(clip_.num_frames) <= text_.size() / (2 * nc)) {
      clip_.motion.reserve(clip_.num_frames * nc);
    }
    int f = 0;
    while (lines.next(line)) {
      split_blanks(line, tok);
      if (tok.empty()) continue;
      if (f == clip_.num_frames) break;  // rows past the declared count are ignored (Boxing_Toes.bvh has one)
      if (tok.size() != nc) {
        bad(lines.number(), "frame " + std::to_string(f) + ": expected " + std::to_string(nc) + " values, found " +
                                std::to_string(tok.size()));
      }
      for (size_t k = 0; k < nc; ++k) {
        float v;
        if (!parse_number(tok[k], v)) {
          bad(lines.number(), "frame " + std::to_string(f) + ", value " + std::to_string(k) + ": '" +
                                  std::string(tok[k]) + "' is not a number");
        }
        clip_.motion.push_back(v);
      }
      ++f;
    }
    if (nc == 0) f = clip_.num_frames;  // a clip without channels has empty rows
    if (f != clip_.num_frames) {
      fail(ErrorCode::kFormat, where_ + ": declares " + std::to_string(clip_.num_frames) + " frames, found " +
                                   std::to_string(f) + " (truncated?)");
    }
  }

  std::string_view text_;
  const std::string& where_;
  std::vector<Token> tokens_;
  size_t pos_ = 0;
  BvhClip clip_;
};

using Mat3 = std::array<double, 9>;

Mat3 mul(const Mat3& a, const Mat3& b) {
  Mat3 c{};
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      c[3 * i + j] = a[3 * i] * b[j] + a[3 * i + 1] * b[3 + j] + a[3 * i + 2] * b[6 + j];
    }
  }
  return c;
}

Mat3 axis_rotation(int axis, double degrees) {
  const double r = degrees * (3.14159265358979323846 / 180.0), c = std::cos(r), s = std::sin(r);
  switch (axis) {
    case 0:
      return {1, 0, 0, 0, c, -s, 0, s, c};
    case 1:
      return {c, 0, s, 0, 1, 0, -s, 0, c};
    default:
      return {c, -s, 0, s, c, 0, 0, 0, 1};
  }
}

void check_index(const BvhClip& clip, int frame, int joint, const char* fn) {
  if (frame < 0 || frame >= clip.num_frames) {
    fail(ErrorCode::kInvalidArgument,
         std::string(fn) + ": frame " + std::to_string(frame) + " outside 0.." + std::to_string(clip.num_frames - 1));
  }
  if (joint < 0 || joint >= static_cast<int>(clip.joints.size())) {
    fail(ErrorCode::kInvalidArgument, std::string(fn) + ": joint " + std::to_string(joint) + " outside 0.." +
                                          std::to_string(clip.joints.size() - 1));
  }
}

// Local rotation and translation (offset + position channels) of one joint.
void local_transform(const BvhClip& clip, int frame, int joint, Mat3& rot, double t[3]) {
  const BvhJoint& j = clip.joints[joint];
  const float* row = clip.frame(frame) + j.channel_offset;
  rot = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  for (int k = 0; k < 3; ++k) t[k] = j.offset[k];
  for (size_t c = 0; c < j.channels.size(); ++c) {
    const int ch = j.channels[c];
    if (ch <= kZposition) {
      t[ch] += row[c];
    } else {
      rot = mul(rot, axis_rotation(ch - kXrotation, row[c]));  // intrinsic: later channels act first
    }
  }
}

}  // namespace

int BvhClip::find_joint(const std::string& name) const {
  for (size_t i = 0; i < joints.size(); ++i) {
    if (joints[i].name == name) return static_cast<int>(i);
  }
  return -1;
}

BvhClip parse_bvh(const std::string& text, const std::string& where) { return BvhParser(text, where).run(); }

BvhClip read_bvh(const std::string& path) {
  const std::vector<unsigned char> bytes = read_file(path);
  return parse_bvh(std::string(bytes.begin(), bytes.end()), path);
}

std::array<float, 9> rotation_matrix(const BvhClip& clip, int frame, int joint) {
  check_index(clip, frame, joint, "rotation_matrix");
  Mat3 r;
  double t[3];
  local_transform(clip, frame, joint, r, t);
  std::array<float, 9> out;
  for (int i = 0; i < 9; ++i) out[i] = static_cast<float>(r[i]);
  return out;
}

BvhPose forward_kinematics(const BvhClip& clip, int frame) {
  check_index(clip, frame, 0, "forward_kinematics");
  const size_t nj = clip.joints.size();
  std::vector<Mat3> g(nj);
  std::vector<double> p(3 * nj);
  for (size_t j = 0; j < nj; ++j) {
    Mat3 r;
    double t[3];
    local_transform(clip, frame, static_cast<int>(j), r, t);
    const int par = clip.joints[j].parent;
    if (par < 0) {
      g[j] = r;
      for (int k = 0; k < 3; ++k) p[3 * j + k] = t[k];
      continue;
    }
    const Mat3& gp = g[par];
    for (int k = 0; k < 3; ++k) {
      p[3 * j + k] = p[3 * par + k] + gp[3 * k] * t[0] + gp[3 * k + 1] * t[1] + gp[3 * k + 2] * t[2];
    }
    g[j] = mul(gp, r);
  }
  BvhPose out;
  out.rotations.resize(9 * nj);
  out.positions.resize(3 * nj);
  for (size_t j = 0; j < nj; ++j) {
    for (int i = 0; i < 9; ++i) out.rotations[9 * j + i] = static_cast<float>(g[j][i]);
    for (int k = 0; k < 3; ++k) out.positions[3 * j + k] = static_cast<float>(p[3 * j + k]);
  }
  return out;
}

std::vector<float> global_positions(const BvhClip& clip, int frame) {
  return forward_kinematics(clip, frame).positions;
}

}  // namespace skirt::io
