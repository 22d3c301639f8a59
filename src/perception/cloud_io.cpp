// PCD (through PCL's reader) and `kart decode` CSV input for offline runs.
#include "kart/perception/cloud_io.hpp"

#include <pcl/PCLPointCloud2.h>
#include <pcl/conversions.h>
#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>
#include <vector>

namespace kart::perception {

PointCloud read_pcd(const std::string& path) {
  pcl::PCLPointCloud2 blob;
  pcl::PCDReader reader;
  if (reader.read(path, blob) < 0) throw CloudFileError(path + ": cannot read as a PCD file");
  bool has_x = false, has_y = false, has_z = false, has_i = false;
  for (const auto& f : blob.fields) {
    has_x |= f.name == "x";
    has_y |= f.name == "y";
    has_z |= f.name == "z";
    has_i |= f.name == "intensity";
  }
  if (!has_x || !has_y || !has_z) throw CloudFileError(path + ": the PCD file has no x, y, z fields");
  PointCloud out;
  if (has_i) {
    pcl::PointCloud<pcl::PointXYZI> cloud;
    pcl::fromPCLPointCloud2(blob, cloud);
    out.points.reserve(cloud.size());
    for (const auto& q : cloud) out.points.push_back(PointXYZIRT{q.x, q.y, q.z, q.intensity, 0, 0.f});
  } else {
    pcl::PointCloud<pcl::PointXYZ> cloud;
    pcl::fromPCLPointCloud2(blob, cloud);
    out.points.reserve(cloud.size());
    for (const auto& q : cloud) out.points.push_back(PointXYZIRT{q.x, q.y, q.z, 0.f, 0, 0.f});
  }
  return out;
}

PointCloud read_decoded_csv(const std::string& path, int revolution) {
  std::ifstream in(path);
  if (!in) throw CloudFileError(path + ": cannot open the file");
  std::string line;
  if (!std::getline(in, line)) throw CloudFileError(path + ": the file is empty");
  if (!line.empty() && line.back() == '\r') line.pop_back();
  const std::string expected = "revolution,x,y,z,intensity,ring,azimuth_deg,time_s,return";
  if (line != expected) throw CloudFileError(path + ": expected the header '" + expected + "', got '" + line + "'");

  struct Rev {
    std::vector<PointXYZIRT> points;
    std::array<bool, 360> azimuth_seen{};
  };
  std::map<long, Rev> revs;
  long line_no = 1;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.empty() || line == "\r") continue;
    // Eight numbers, then the return type (a name such as "strongest", or a number).
    double v[8];
    const char* s = line.c_str();
    char* end = nullptr;
    for (int k = 0; k < 8; ++k) {
      v[k] = std::strtod(s, &end);
      if (end == s || *end != ',') {
        throw CloudFileError(path + ":" + std::to_string(line_no) +
                             ": expected 8 comma-separated numbers and a return type");
      }
      s = end + 1;
    }
    Rev& r = revs[static_cast<long>(v[0])];
    PointXYZIRT q;
    q.x = static_cast<float>(v[1]);
    q.y = static_cast<float>(v[2]);
    q.z = static_cast<float>(v[3]);
    q.intensity = static_cast<float>(v[4]);
    q.ring = static_cast<std::uint16_t>(std::clamp(v[5], 0.0, 65535.0));
    q.time = static_cast<float>(v[7]);
    r.points.push_back(q);
    if (std::isfinite(v[6])) {
      const int bin = static_cast<int>(std::floor(std::fmod(std::fmod(v[6], 360.0) + 360.0, 360.0)));
      r.azimuth_seen[static_cast<std::size_t>(std::clamp(bin, 0, 359))] = true;
    }
  }
  if (revs.empty()) throw CloudFileError(path + ": no points");
  const Rev* chosen = nullptr;
  long chosen_no = -1;
  if (revolution >= 0) {
    auto it = revs.find(revolution);
    if (it == revs.end()) throw CloudFileError(path + ": no revolution " + std::to_string(revolution));
    chosen = &it->second;
    chosen_no = it->first;
  } else {
    for (const auto& [no, r] : revs) {
      if (std::count(r.azimuth_seen.begin(), r.azimuth_seen.end(), true) >= 300) {
        chosen = &r;
        chosen_no = no;
        break;
      }
    }
    if (!chosen) throw CloudFileError(path + ": no revolution has returns over 300 of the 360 degrees (use --revolution N)");
  }
  PointCloud out;
  out.seq = static_cast<std::uint32_t>(chosen_no);
  out.points = chosen->points;
  return out;
}

}  // namespace kart::perception
