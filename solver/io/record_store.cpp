// Append-only record files: see record_store.hpp. HDF5 1.10 C API; the rows are copied in the
// file's own types, so a merged file holds the segments' bits.
#include "solver/io/record_store.hpp"

#include <algorithm>
#include <limits>
#include <optional>
#include <system_error>
#include <utility>

#include "solver/io/hdf5_writer.hpp"

namespace sluice {

namespace fs = std::filesystem;

namespace {

using h5::Handle;

constexpr std::uint64_t kAll = std::numeric_limits<std::uint64_t>::max();

std::optional<std::uint64_t> read_u64(hid_t obj, const char* name) {
  if (H5Aexists(obj, name) <= 0) return std::nullopt;
  const hid_t a = H5Aopen(obj, name, H5P_DEFAULT);
  if (a < 0) return std::nullopt;
  std::uint64_t v = 0;
  const herr_t rc = H5Aread(a, H5T_NATIVE_UINT64, &v);
  H5Aclose(a);
  if (rc < 0) return std::nullopt;
  return v;
}

Handle open_read(const fs::path& file) {
  return Handle(H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose, ("open " + file.string()).c_str());
}

Handle open_group(hid_t file, const std::string& group) {
  return Handle(H5Gopen2(file, group.c_str(), H5P_DEFAULT), H5Gclose, ("open the group " + group).c_str());
}

/// The row counts (and with `first`, the segment offsets) of each table of `file`; nullopt when
/// the file or an attribute does not read.
std::optional<std::pair<std::vector<std::uint64_t>, std::vector<std::uint64_t>>> table_rows(
    const fs::path& file, const std::vector<RecordTable>& tables, bool segment) {
  if (H5Fis_hdf5(file.c_str()) <= 0) return std::nullopt;
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f < 0) return std::nullopt;
  std::vector<std::uint64_t> count, first;
  bool ok = true;
  for (const RecordTable& t : tables) {
    const hid_t g = H5Gopen2(f, t.group.c_str(), H5P_DEFAULT);
    if (g < 0) {
      ok = false;
      break;
    }
    const auto c = read_u64(g, t.count_attribute.c_str());
    const auto o = segment ? read_u64(g, segment_first_attribute) : std::optional<std::uint64_t>(0);
    H5Gclose(g);
    if (!c || !o) {
      ok = false;
      break;
    }
    count.push_back(*c);
    first.push_back(*o);
  }
  H5Fclose(f);
  if (!ok) return std::nullopt;
  return std::make_pair(count, first);
}

struct Segment {
  unsigned long number;
  fs::path file;
  std::vector<std::uint64_t> count, first;
};

bool segment_name(const fs::path& p, unsigned long& number) {
  const std::string n = p.filename().string();
  if (n.size() < 4 || n.substr(n.size() - 3) != ".h5" || n.size() - 3 > 12) return false;
  const std::string digits = n.substr(0, n.size() - 3);
  if (!std::all_of(digits.begin(), digits.end(), [](char c) { return c >= '0' && c <= '9'; })) return false;
  number = std::stoul(digits);
  return true;
}

std::vector<fs::path> segment_files(const fs::path& dir) {
  std::vector<std::pair<unsigned long, fs::path>> v;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return {};
  for (const auto& e : fs::directory_iterator(dir)) {
    unsigned long n = 0;
    if (e.is_regular_file() && segment_name(e.path(), n)) v.emplace_back(n, e.path());
  }
  std::sort(v.begin(), v.end());
  std::vector<fs::path> out;
  for (auto& [n, p] : v) out.push_back(std::move(p));
  return out;
}

/// The segments of `dir` in number order; false when one does not read.
bool scan(const fs::path& dir, const std::vector<RecordTable>& tables, std::vector<Segment>& out) {
  out.clear();
  for (const fs::path& p : segment_files(dir)) {
    unsigned long n = 0;
    segment_name(p, n);
    const auto r = table_rows(p, tables, true);
    if (!r) return false;
    out.push_back(Segment{n, p, r->first, r->second});
  }
  return true;
}

herr_t copy_attribute(hid_t from, const char* name, const H5A_info_t* /*info*/, void* to) {
  const hid_t a = H5Aopen(from, name, H5P_DEFAULT);
  if (a < 0) return -1;
  const hid_t type = H5Aget_type(a), space = H5Aget_space(a);
  const auto n = static_cast<std::size_t>(H5Sget_simple_extent_npoints(space));
  std::vector<unsigned char> bytes(std::max<std::size_t>(1, n * H5Tget_size(type)));
  herr_t rc = H5Aread(a, type, bytes.data());
  if (rc >= 0) {
    const hid_t b = H5Acreate2(*static_cast<hid_t*>(to), name, type, space, H5P_DEFAULT, H5P_DEFAULT);
    rc = b < 0 ? -1 : H5Awrite(b, type, bytes.data());
    if (b >= 0) H5Aclose(b);
  }
  H5Sclose(space);
  H5Tclose(type);
  H5Aclose(a);
  return rc < 0 ? -1 : 0;
}

void remove_file(const fs::path& p) {
  std::error_code ec;
  fs::remove(p, ec);
  if (ec) throw OutputError(p.string() + ": cannot remove: " + ec.message());
}

}  // namespace

RecordStore::RecordStore(fs::path file, std::vector<RecordTable> tables, Extra segment_header)
    : file_(std::move(file)), tables_(std::move(tables)), segment_header_(std::move(segment_header)) {
  dir_ = file_;
  dir_.replace_extension(".d");
}

void RecordStore::clear() const {
  std::error_code ec;
  fs::remove_all(dir_, ec);
  if (ec) throw OutputError(dir_.string() + ": cannot remove: " + ec.message());
  remove_file(file_);
}

fs::path RecordStore::next_segment() const {
  const std::vector<fs::path> v = segment_files(dir_);
  unsigned long n = 0;
  if (!v.empty() && segment_name(v.back(), n)) ++n;
  std::string name = std::to_string(n);
  if (name.size() < 6) name.insert(0, 6 - name.size(), '0');
  return dir_ / (name + ".h5");
}

bool RecordStore::sources(const std::vector<std::uint64_t>& limit, std::vector<Source>& out) const {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  out.clear();
  const std::size_t nt = tables_.size();
  const std::vector<std::uint64_t> lim = limit.empty() ? std::vector<std::uint64_t>(nt, kAll) : limit;
  std::vector<Segment> segs;
  if (!scan(dir_, tables_, segs)) return false;
  std::error_code ec;
  const bool have_base = fs::exists(file_, ec);
  std::vector<std::uint64_t> base(nt, 0);
  if (have_base) {
    const auto r = table_rows(file_, tables_, false);
    if (!r) return false;
    base = r->first;
  }
  std::vector<std::uint64_t> pos = segs.empty() ? base : segs.front().first;
  for (std::size_t t = 0; t < nt; ++t)
    if (pos[t] > base[t]) return false;   // the base lacks rows before the first segment
  if (std::any_of(pos.begin(), pos.end(), [](std::uint64_t v) { return v > 0; })) {
    Source s{file_, {}};
    for (std::size_t t = 0; t < nt; ++t) s.rows.push_back(std::min(pos[t], lim[t]));
    out.push_back(std::move(s));
  }
  for (const Segment& g : segs) {
    if (g.first != pos) return false;   // a gap or an overlap
    bool beyond = true;
    Source s{g.file, {}};
    for (std::size_t t = 0; t < nt; ++t) {
      beyond = beyond && g.first[t] >= lim[t] && !limit.empty();
      s.rows.push_back(g.first[t] >= lim[t] ? 0 : std::min(g.count[t], lim[t] - g.first[t]));
      pos[t] += g.count[t];
    }
    if (beyond) break;
    out.push_back(std::move(s));
  }
  if (!limit.empty())
    for (std::size_t t = 0; t < nt; ++t)
      if (pos[t] < lim[t]) return false;
  return true;
}

void RecordStore::concatenate(const fs::path& file, const std::vector<Source>& src, const std::vector<std::uint64_t>& first,
                              const Extra& extra) const {
  if (src.empty()) throw OutputError(file.string() + ": no records to write (no segment in " + dir_.string() + ")");
  h5::write_file(file, [&](hid_t f) {
    if (extra) extra(f);
    for (std::size_t t = 0; t < tables_.size(); ++t) {
      const RecordTable& tab = tables_[t];
      std::uint64_t total = 0;
      for (const Source& s : src) total += s.rows[t];
      std::optional<Handle> own;
      if (tab.group != "/") own.emplace(h5::group(f, tab.group.c_str()));
      const hid_t g = own ? own->get() : f;
      h5::scalar_attribute(g, tab.count_attribute.c_str(), H5T_NATIVE_UINT64, total);
      if (!first.empty()) h5::scalar_attribute(g, segment_first_attribute, H5T_NATIVE_UINT64, first[t]);
      // The datasets take type, row shape and attributes from the first source.
      std::vector<Handle> sets, types;
      std::vector<std::vector<hsize_t>> shapes;
      {
        const Handle sf = open_read(src.front().file);
        const Handle sg = open_group(sf.get(), tab.group);
        for (const std::string& name : tab.datasets) {
          const Handle from(H5Dopen2(sg.get(), name.c_str(), H5P_DEFAULT), H5Dclose, ("open the dataset " + name).c_str());
          types.emplace_back(H5Dget_type(from.get()), H5Tclose, "read a dataset type");
          const Handle space(H5Dget_space(from.get()), H5Sclose, "read a dataspace");
          std::vector<hsize_t> dims(static_cast<std::size_t>(std::max(1, H5Sget_simple_extent_ndims(space.get()))));
          H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr);
          dims[0] = total;
          const Handle out_space(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr), H5Sclose,
                                 "create a dataspace");
          const Handle dcpl = h5::untimed(H5P_DATASET_CREATE);
          sets.emplace_back(H5Dcreate2(g, name.c_str(), types.back().get(), out_space.get(), H5P_DEFAULT, dcpl.get(),
                                       H5P_DEFAULT),
                            H5Dclose, ("create the dataset " + name).c_str());
          hid_t to = sets.back().get();
          hsize_t idx = 0;
          h5::check(H5Aiterate2(from.get(), H5_INDEX_NAME, H5_ITER_INC, &idx, copy_attribute, &to), "copy the attributes");
          shapes.push_back(dims);
        }
      }
      std::uint64_t offset = 0;
      std::vector<unsigned char> buf;
      for (const Source& s : src) {
        const hsize_t rows = s.rows[t];
        if (rows == 0) continue;
        const Handle sf = open_read(s.file);
        const Handle sg = open_group(sf.get(), tab.group);
        for (std::size_t d = 0; d < tab.datasets.size(); ++d) {
          const std::string& name = tab.datasets[d];
          const Handle from(H5Dopen2(sg.get(), name.c_str(), H5P_DEFAULT), H5Dclose, ("open the dataset " + name).c_str());
          const Handle space(H5Dget_space(from.get()), H5Sclose, "read a dataspace");
          std::vector<hsize_t> dims = shapes[d];
          const int rank = H5Sget_simple_extent_ndims(space.get());
          std::vector<hsize_t> have(static_cast<std::size_t>(std::max(rank, 1)));
          H5Sget_simple_extent_dims(space.get(), have.data(), nullptr);
          dims[0] = rows;
          if (have.size() != dims.size() || have[0] < rows || !std::equal(dims.begin() + 1, dims.end(), have.begin() + 1))
            throw OutputError("HDF5: " + s.file.string() + ": the dataset " + name + " has another shape");
          hsize_t values = 1;
          for (const hsize_t v : dims) values *= v;
          buf.resize(values * H5Tget_size(types[d].get()));
          const std::vector<hsize_t> start(dims.size(), 0);
          h5::check(H5Sselect_hyperslab(space.get(), H5S_SELECT_SET, start.data(), nullptr, dims.data(), nullptr),
                    "select rows");
          const Handle mem(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr), H5Sclose,
                           "create a dataspace");
          h5::check(H5Dread(from.get(), types[d].get(), mem.get(), space.get(), H5P_DEFAULT, buf.data()), "read rows");
          const Handle dst(H5Dget_space(sets[d].get()), H5Sclose, "read a dataspace");
          std::vector<hsize_t> at(dims.size(), 0);
          at[0] = offset;
          h5::check(H5Sselect_hyperslab(dst.get(), H5S_SELECT_SET, at.data(), nullptr, dims.data(), nullptr),
                    "select rows");
          h5::check(H5Dwrite(sets[d].get(), types[d].get(), mem.get(), dst.get(), H5P_DEFAULT, buf.data()), "write rows");
        }
        offset += rows;
      }
    }
  });
}

void RecordStore::resume(const std::vector<std::uint64_t>& rows, const std::vector<fs::path>& elsewhere) const {
  std::vector<Source> src;
  if (sources(rows, src)) {
    // Newest first, so that the store stays contiguous if this is interrupted.
    std::vector<Segment> segs;
    scan(dir_, tables_, segs);
    for (auto it = segs.rbegin(); it != segs.rend(); ++it) {
      bool beyond = true, past = false;
      std::vector<std::uint64_t> keep;
      for (std::size_t t = 0; t < tables_.size(); ++t) {
        beyond = beyond && it->first[t] >= rows[t];
        past = past || it->first[t] + it->count[t] > rows[t];
        keep.push_back(it->first[t] >= rows[t] ? 0 : std::min(it->count[t], rows[t] - it->first[t]));
      }
      if (beyond) {
        remove_file(it->file);
      } else if (past) {
        concatenate(it->file, {Source{it->file, keep}}, it->first, segment_header_);
      } else {
        break;
      }
    }
    return;
  }
  std::error_code ec;
  for (const fs::path& d : elsewhere) {
    const RecordStore other(d / file_.filename(), tables_, segment_header_);
    if (fs::equivalent(other.file_.parent_path(), file_.parent_path(), ec) || !other.sources(rows, src)) continue;
    clear();
    fs::create_directories(dir_, ec);
    if (ec) throw OutputError(dir_.string() + ": cannot create the folder: " + ec.message());
    concatenate(dir_ / "000000.h5", src, std::vector<std::uint64_t>(tables_.size(), 0), segment_header_);
    return;
  }
  std::string where = file_.parent_path().string();
  for (const fs::path& d : elsewhere) where.append(", ").append(d.string());
  throw OutputError(file_.string() + ": the records before the checkpoint are missing: neither " + where +
                    " holds them (" + file_.filename().string() + " and " + dir_.filename().string() + "/)");
}

void RecordStore::merge(const Extra& extra) const {
  std::vector<Source> src;
  if (!sources({}, src))
    throw OutputError(file_.string() + ": the record segments in " + dir_.string() + " do not follow each other");
  concatenate(file_, src, {}, extra);
  for (const fs::path& p : segment_files(dir_)) remove_file(p);
  std::error_code ec;
  fs::remove_all(dir_, ec);
  if (ec) throw OutputError(dir_.string() + ": cannot remove: " + ec.message());
}

}  // namespace sluice
