#include "core/mesh/read_ply.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include "absl/functional/function_ref.h"
#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "core/mesh/mesh_reader_util.h"

namespace fuzzygeo {
namespace {

using mesh_reader_internal::Bad;
using mesh_reader_internal::CheckCoordinateValue;
using mesh_reader_internal::CheckCount;
using mesh_reader_internal::CheckFaceLimit;
using mesh_reader_internal::CheckVertexLimit;
using mesh_reader_internal::IsDecimal;
using mesh_reader_internal::IsInt32;
using mesh_reader_internal::IsInteger;
using mesh_reader_internal::kAxis;
using mesh_reader_internal::LineTokens;
using mesh_reader_internal::PolygonSoup;
using mesh_reader_internal::Quote;
using mesh_reader_internal::Tokens;

enum class PlyType { kInt8, kUint8, kInt16, kUint16, kInt32, kUint32, kFloat32, kFloat64 };

// The type names in the order OpenMesh's header parser tried them: for a property named like
// a type ("property uchar float"), it took whichever of the two names comes first here.
constexpr struct {
  const char* name;
  PlyType type;
} kTypes[] = {
    {"float32", PlyType::kFloat32}, {"float64", PlyType::kFloat64}, {"float", PlyType::kFloat32},
    {"double", PlyType::kFloat64},  {"int8", PlyType::kInt8},       {"uint8", PlyType::kUint8},
    {"char", PlyType::kInt8},       {"uchar", PlyType::kUint8},     {"int32", PlyType::kInt32},
    {"uint32", PlyType::kUint32},   {"int", PlyType::kInt32},       {"uint", PlyType::kUint32},
    {"int16", PlyType::kInt16},     {"uint16", PlyType::kUint16},   {"short", PlyType::kInt16},
    {"ushort", PlyType::kUint16}};

bool ParsePlyType(absl::string_view name, PlyType* type) {
  for (const auto& t : kTypes) {
    if (name == t.name) {
      *type = t.type;
      return true;
    }
  }
  return false;
}

size_t PlySize(PlyType t) {
  switch (t) {
    case PlyType::kInt8:
    case PlyType::kUint8:
      return 1;
    case PlyType::kInt16:
    case PlyType::kUint16:
      return 2;
    case PlyType::kInt32:
    case PlyType::kUint32:
    case PlyType::kFloat32:
      return 4;
    case PlyType::kFloat64:
      return 8;
  }
  return 0;
}

bool IsIntegerType(PlyType t) { return t != PlyType::kFloat32 && t != PlyType::kFloat64; }

// What OpenMesh's PLY reader did with a property: the restrictions below are where it misread.
enum class Role {
  kOther,     // skipped (one token, or the type's size)
  kPosition,  // vertex x y z, read as floats
  kFloat,     // vertex nx ny nz u v s t, read as floats
  kColour,    // vertex red green blue alpha diffuse_*, face red green blue alpha
  kIndices,   // the face's vertex_indices / vertex_index list
};

struct PlyProperty {
  std::string name;
  std::string type_name;  // as written
  PlyType type = PlyType::kFloat32;
  bool is_list = false;
  std::string count_type_name;
  PlyType count_type = PlyType::kUint8;
  long line = 0;  // header line
  Role role = Role::kOther;
};

struct PlyElement {
  std::string name;
  long count = 0;
  long line = 0;
  std::vector<PlyProperty> properties;
};

// Reads one binary value as double; false if out of data.
class BinaryCursor {
 public:
  BinaryCursor(absl::string_view data, bool big_endian) : data_(data), big_endian_(big_endian) {}
  bool Read(PlyType type, double* out) {
    const size_t n = PlySize(type);
    if (pos_ + n > data_.size()) return false;
    unsigned char b[8];
    std::memcpy(b, data_.data() + pos_, n);
    if (big_endian_) std::reverse(b, b + n);
    pos_ += n;
    switch (type) {
      case PlyType::kInt8:
        *out = static_cast<int8_t>(b[0]);
        break;
      case PlyType::kUint8:
        *out = b[0];
        break;
      case PlyType::kInt16:
        *out = Load<int16_t>(b);
        break;
      case PlyType::kUint16:
        *out = Load<uint16_t>(b);
        break;
      case PlyType::kInt32:
        *out = Load<int32_t>(b);
        break;
      case PlyType::kUint32:
        *out = Load<uint32_t>(b);
        break;
      case PlyType::kFloat32:
        *out = Load<float>(b);
        break;
      case PlyType::kFloat64:
        *out = Load<double>(b);
        break;
    }
    return true;
  }
  size_t offset() const { return pos_; }
  size_t data_size() const { return data_.size(); }

 private:
  template <typename T>
  static T Load(const unsigned char* b) {
    T v;
    std::memcpy(&v, b, sizeof(T));
    return v;
  }
  absl::string_view data_;
  bool big_endian_;
  size_t pos_ = 0;
};

Role RoleOf(absl::string_view element, const PlyProperty& p) {
  if (element == "vertex" && !p.is_list) {
    if (p.name == "x" || p.name == "y" || p.name == "z") return Role::kPosition;
    for (const char* n : {"nx", "ny", "nz", "u", "v", "s", "t"}) {
      if (p.name == n) return Role::kFloat;
    }
    for (const char* n :
         {"red", "green", "blue", "alpha", "diffuse_red", "diffuse_green", "diffuse_blue"}) {
      if (p.name == n) return Role::kColour;
    }
  }
  if (element == "face") {
    if (p.is_list && (p.name == "vertex_indices" || p.name == "vertex_index")) {
      return Role::kIndices;
    }
    if (!p.is_list) {
      for (const char* n : {"red", "green", "blue", "alpha"}) {
        if (p.name == n) return Role::kColour;
      }
    }
  }
  return Role::kOther;
}

// The bytes OpenMesh's binary reader consumed for a property (a list other than the vertex
// indices it took for one value): where this is not the property's size, it read the rest of
// the element out of step.
size_t BinaryBytesRead(const PlyProperty& p) {
  if (p.is_list) return PlySize(p.type);
  switch (p.role) {
    case Role::kPosition:
    case Role::kFloat:  // read into a float: only float and double were converted
      return IsIntegerType(p.type) ? 0 : PlySize(p.type);
    case Role::kColour:  // read into an int, or a float from float
      return p.type == PlyType::kFloat64 ? 0 : PlySize(p.type);
    case Role::kIndices:
    case Role::kOther:
      break;
  }
  // A property named like a type ("property uchar float") was given whichever of the two type
  // names comes first in kTypes.
  for (const auto& t : kTypes) {
    if (p.type_name == t.name || p.name == t.name) return PlySize(t.type);
  }
  return PlySize(p.type);
}

// Why OpenMesh's binary reader misread a record holding `p`, naming its header line; OK when it
// read it as written (lists other than the vertex indices only when empty, checked per record).
absl::Status BinaryMisread(const PlyProperty& p) {
  if (p.role == Role::kIndices) {
    if (IsIntegerType(p.type)) return absl::OkStatus();
    return Bad(p.line, absl::StrCat("binary PLY: the vertex indices have the type ",
                                    Quote(p.type_name), "; they must be integers"));
  }
  if (p.is_list) {
    if (PlySize(p.count_type) == PlySize(p.type)) return absl::OkStatus();
    return Bad(p.line,
               absl::StrCat("binary PLY: list '", p.name, "' has a length type (",
                            p.count_type_name, ") of another size than its values (", p.type_name,
                            "), which is supported only after the "
                            "faces' vertex indices"));
  }
  if (BinaryBytesRead(p) == PlySize(p.type)) return absl::OkStatus();
  switch (p.role) {
    case Role::kPosition:
    case Role::kFloat:
      return Bad(p.line, absl::StrCat("binary PLY: '", p.name, "' has the integer type ",
                                      Quote(p.type_name),
                                      "; coordinates, normals and texture coordinates must be "
                                      "float or double"));
    case Role::kColour:
      return Bad(p.line, absl::StrCat("binary PLY: colour '", p.name, "' has the type ",
                                      Quote(p.type_name), "; colours must be integers or float"));
    default:
      return Bad(p.line,
                 absl::StrCat("binary PLY: a property named like a type of another "
                              "size (",
                              Quote(p.type_name), " ", Quote(p.name), ") is not supported"));
  }
}

// The restrictions the header shows (see read_ply.h). `read` gets which elements OpenMesh's
// reader went through, those up to the faces that have records.
absl::Status CheckStructure(const std::vector<PlyElement>& elements, size_t vertex_at,
                            size_t face_at, bool binary, std::vector<bool>* read) {
  read->assign(elements.size(), false);
  int coordinates = 0;  // scalar x, y, z over every "vertex" element
  for (size_t i = 0; i < elements.size(); ++i) {
    const PlyElement& e = elements[i];
    for (const PlyProperty& p : e.properties) {
      if (p.is_list && p.count_type_name != "uchar" && p.count_type_name != "uint8" &&
          p.count_type_name != "uint16" && p.count_type_name != "int") {
        return Bad(p.line, absl::StrCat("list '", p.name, "' has the length type ",
                                        Quote(p.count_type_name),
                                        ": only uchar, uint8, uint16 and int are supported"));
      }
      if (e.name == "vertex" && !p.is_list && (p.name == "x" || p.name == "y" || p.name == "z")) {
        ++coordinates;
      }
    }
    if (e.name == "vertex" && i != vertex_at && e.count > 0) {
      return Bad(e.line, "a second 'vertex' element with records: only one is supported");
    }
    if (e.name == "face" && i != face_at) {
      return Bad(elements[face_at].line, "a second 'face' element: only one is supported");
    }
    (*read)[i] = i <= face_at && e.count > 0;
  }
  if (face_at < vertex_at) {
    return Bad(elements[face_at].line, "the 'face' element must follow the 'vertex' element");
  }
  if (!binary && coordinates != 3) {
    return Bad(elements[vertex_at].line,
               "the vertex element has more than one x, y or z property (or another 'vertex' "
               "element has them)");
  }
  const PlyElement& face = elements[face_at];
  if (face.count > 0) {
    if (face.properties[0].role != Role::kIndices) {
      return Bad(face.properties[0].line,
                 absl::StrCat("the face element's first property must be its vertex_indices "
                              "list; ",
                              Quote(face.properties[0].name), " comes before it"));
    }
    for (size_t i = 1; i < face.properties.size(); ++i) {
      if (face.properties[i].role == Role::kIndices) {
        return Bad(face.properties[i].line, "the face element has two vertex index lists");
      }
    }
  }
  return absl::OkStatus();
}

// The restrictions one ASCII value shows, for the properties OpenMesh's reader parsed itself
// (a colour into an int, a normal or texture coordinate into a float): it stopped inside a
// token such as "0.5" or failed on "1e300", and read the rest of the file out of step.
// (x, y and z are checked as coordinates.) `where` gives "line N: ".
absl::Status CheckAsciiValue(const PlyProperty& p, absl::string_view token,
                             absl::FunctionRef<std::string()> where, absl::string_view element,
                             long record) {
  if (p.role == Role::kColour && p.type != PlyType::kFloat32) {
    if (IsInt32(token)) return absl::OkStatus();
    return absl::InvalidArgumentError(absl::StrCat(
        where(), element, " ", record, ": colour '", p.name, "' = ", Quote(token),
        " is not an integer in 32 bits, which a colour of type ", p.type_name, " must be"));
  }
  if (p.role != Role::kColour && p.role != Role::kFloat) return absl::OkStatus();
  float value;
  if (absl::SimpleAtof(token, &value) && std::isfinite(value)) return absl::OkStatus();
  return absl::InvalidArgumentError(absl::StrCat(where(), element, " ", record, ": '", p.name,
                                                 "' = ", Quote(token),
                                                 " is not a number in single precision"));
}

// An ASCII vertex index of a float-typed list: OpenMesh's reader read it into an unsigned int,
// so it had to be written as an integer; only the very last one of the data (after which it
// read nothing that mattered) could carry a fraction, as long as its integer digits alone give
// its value ("2.0", "2e0").
absl::Status CheckAsciiIndex(absl::string_view token, double value, bool last_of_data,
                             absl::FunctionRef<std::string()> where, long record) {
  if (IsInteger(token)) return absl::OkStatus();
  if (last_of_data) {
    size_t digits = token[0] == '+' || token[0] == '-' ? 1 : 0;
    const size_t start = digits;
    while (digits < token.size() &&
           absl::ascii_isdigit(static_cast<unsigned char>(token[digits]))) {
      ++digits;
    }
    double prefix;
    if (digits > start && absl::SimpleAtod(token.substr(0, digits), &prefix) && prefix == value) {
      return absl::OkStatus();
    }
  }
  return absl::InvalidArgumentError(absl::StrCat(where(), "face ", record, ": vertex index ",
                                                 Quote(token), " is not written as an integer"));
}

absl::Status ParsePly(absl::string_view bytes, const MeshReadLimits& limits, PolygonSoup* soup) {
  if (!absl::StartsWith(bytes, "ply")) {
    return absl::InvalidArgumentError(
        "not a PLY file: it must start with 'ply' and have an 'end_header' line");
  }
  // The header, line by line (a reader that takes it as a token stream loops for ever when no
  // token is exactly "end_header", and reads "obj_info" lines as keywords).
  LineTokens header(bytes, /*strip_comments=*/false);
  std::string format;
  std::vector<PlyElement> elements;
  size_t body = absl::string_view::npos;
  while (header.Next()) {
    const absl::Span<const absl::string_view> t = header.tokens();
    if (header.number() == 1) {
      if (t.size() != 1 || t[0] != "ply") return Bad(1, "expected 'ply' alone on the first line");
      continue;
    }
    if (t[0] == "end_header") {
      if (t.size() != 1) return Bad(header.number(), "expected 'end_header' alone on its line");
      const size_t nl = bytes.find('\n', static_cast<size_t>(t[0].data() - bytes.data()));
      body = nl == absl::string_view::npos ? bytes.size() : nl + 1;
      break;
    }
    if (t[0] == "comment" || t[0] == "obj_info") continue;
    if (t[0] == "format") {
      double version;
      if (t.size() != 3 || !IsDecimal(t[2]) || !absl::SimpleAtod(t[2], &version)) {
        return Bad(header.number(),
                   "expected 'format ascii|binary_little_endian|binary_big_endian VERSION'");
      }
      // OpenMesh's reader took the first line after "ply" for the format and ignored later
      // ones; this reader goes by the last.
      if (!format.empty() && t[1] != format) {
        soup->Defer(Bad(header.number(), absl::StrCat("a second format line says ", Quote(t[1]),
                                                      ", the first ", Quote(format))));
      }
      if (format.empty() && !elements.empty()) {
        soup->Defer(Bad(header.number(), "the format line must come before the elements"));
      }
      format = std::string(t[1]);
    } else if (t[0] == "element") {
      PlyElement e;
      if (t.size() != 3 || !IsInteger(t[2]) || !absl::SimpleAtoi(t[2], &e.count)) {
        return Bad(header.number(), "expected 'element NAME COUNT'");
      }
      e.name = std::string(t[1]);
      e.line = header.number();
      elements.push_back(std::move(e));
    } else if (t[0] == "property") {
      if (elements.empty()) return Bad(header.number(), "'property' before any 'element'");
      PlyProperty p;
      p.line = header.number();
      if (t.size() == 5 && t[1] == "list") {
        p.is_list = true;
        if (!ParsePlyType(t[2], &p.count_type) || !ParsePlyType(t[3], &p.type)) {
          return Bad(header.number(),
                     absl::StrCat("unknown list type in ", Quote(t[2]), " ", Quote(t[3])));
        }
        p.count_type_name = std::string(t[2]);
        p.type_name = std::string(t[3]);
        p.name = std::string(t[4]);
      } else if (t.size() == 3) {
        if (!ParsePlyType(t[1], &p.type)) {
          return Bad(header.number(), absl::StrCat("unknown property type ", Quote(t[1])));
        }
        p.type_name = std::string(t[1]);
        p.name = std::string(t[2]);
      } else {
        return Bad(header.number(), "expected 'property TYPE NAME' or 'property list T T NAME'");
      }
      p.role = RoleOf(elements.back().name, p);
      elements.back().properties.push_back(std::move(p));
    } else {
      return Bad(header.number(),
                 absl::StrCat("unknown PLY header keyword ", Quote(t[0]),
                              " (header lines are format, element, property, comment, obj_info "
                              "and a last 'end_header' line)"));
    }
  }
  if (body == absl::string_view::npos) {
    return absl::InvalidArgumentError(
        "not a PLY file: it must start with 'ply' and have an 'end_header' line");
  }
  const size_t body_bytes = bytes.size() - body;
  for (const PlyElement& e : elements) {
    if (absl::Status s = CheckCount(e.count, 1, body_bytes, absl::StrCat("'", e.name, "' records"));
        !s.ok()) {
      return s;
    }
  }
  const bool ascii = format == "ascii";
  const bool big = format == "binary_big_endian";
  if (!ascii && !big && format != "binary_little_endian") {
    return absl::InvalidArgumentError(
        absl::StrCat("unknown PLY format ", Quote(format),
                     ": expected ascii, binary_little_endian or binary_big_endian"));
  }
  // The last element of each name is the one read (a file with more is refused below).
  size_t vertex_at = elements.size(), face_at = elements.size();
  for (size_t i = 0; i < elements.size(); ++i) {
    if (elements[i].name == "vertex") vertex_at = i;
    if (elements[i].name == "face") face_at = i;
  }
  if (vertex_at == elements.size()) {
    return absl::InvalidArgumentError("the PLY header has no vertex element");
  }
  const PlyElement* vertex = &elements[vertex_at];
  const PlyElement* face = face_at < elements.size() ? &elements[face_at] : nullptr;
  if (absl::Status s = CheckVertexLimit(vertex->count, limits, "PLY"); !s.ok()) return s;
  if (face != nullptr) {
    if (absl::Status s = CheckFaceLimit(face->count, limits, "PLY"); !s.ok()) return s;
  }
  int axis_property[3] = {-1, -1, -1};
  for (size_t i = 0; i < vertex->properties.size(); ++i) {
    for (int c = 0; c < 3; ++c) {
      if (vertex->properties[i].name == kAxis[c] && !vertex->properties[i].is_list) {
        axis_property[c] = static_cast<int>(i);
      }
    }
  }
  for (int c = 0; c < 3; ++c) {
    if (axis_property[c] < 0) {
      return absl::InvalidArgumentError(
          absl::StrCat("the PLY vertex element has no '", kAxis[c], "' property"));
    }
  }
  int index_property = -1;
  if (face != nullptr) {
    for (size_t i = 0; i < face->properties.size(); ++i) {
      if (face->properties[i].role == Role::kIndices) index_property = static_cast<int>(i);
    }
    if (index_property < 0) {
      return absl::InvalidArgumentError(
          "the PLY face element has no 'vertex_indices' list property");
    }
  }
  const long num_vertices = vertex->count;
  // Which elements OpenMesh's reader went through (with records), and why it misread a
  // binary property there: checked here, reported once the whole data has parsed.
  std::vector<bool> read_before(elements.size(), false);
  if (face != nullptr) {
    soup->Defer(CheckStructure(elements, vertex_at, face_at, !ascii, &read_before));
  }
  std::vector<std::vector<absl::Status>> misread(elements.size());
  for (size_t i = 0; i < elements.size(); ++i) {
    if (ascii || !read_before[i]) continue;
    for (const PlyProperty& p : elements[i].properties) misread[i].push_back(BinaryMisread(p));
  }

  // Records of an element are at least one byte each: reserve no more than the data holds.
  soup->xyz.reserve(3 * std::min<size_t>(num_vertices, body_bytes / 3 + 1));
  if (face != nullptr) {
    soup->sizes.reserve(std::min<size_t>(face->count, body_bytes / 4 + 1));
    soup->corners.reserve(3 * std::min<size_t>(face->count, body_bytes / 4 + 1));
  }
  Tokens tokens(bytes.substr(body));
  BinaryCursor cursor(bytes.substr(body), big);
  const long first_line = header.number() + 1;
  auto where = [&]() {
    return ascii ? absl::StrCat("line ", first_line + tokens.line() - 1, ": ")
                 : absl::StrCat("byte ", body + cursor.offset(), ": ");
  };
  // Reads the next value of the body; InvalidArgument at the end of the data.
  absl::string_view tok;  // the last ASCII token read
  auto next = [&](PlyType type, const PlyElement& e, long record, double* out) -> absl::Status {
    if (ascii) {
      if (!tokens.Next(&tok)) {
        return absl::InvalidArgumentError(absl::StrCat("the PLY header declares ", e.count, " ",
                                                       e.name, " records but the data ends in ",
                                                       e.name, " ", record));
      }
      if (!absl::SimpleAtod(tok, out)) {
        return absl::InvalidArgumentError(
            absl::StrCat(where(), e.name, " ", record, ": ", Quote(tok), " is not a number"));
      }
      // Non-finite values are refused with their own message where they matter.
      if (std::isfinite(*out) && !(IsIntegerType(type) ? IsInteger(tok) : IsDecimal(tok))) {
        return absl::InvalidArgumentError(absl::StrCat(
            where(), e.name, " ", record, ": ", Quote(tok), " is not a plain ",
            IsIntegerType(type) ? "integer, as its property type says" : "decimal number"));
      }
      return absl::OkStatus();
    }
    if (!cursor.Read(type, out)) {
      return absl::InvalidArgumentError(absl::StrCat("the PLY header declares ", e.count, " ",
                                                     e.name, " records but the data ends in ",
                                                     e.name, " ", record));
    }
    return absl::OkStatus();
  };
  for (size_t ei = 0; ei < elements.size(); ++ei) {
    const PlyElement& e = elements[ei];
    const bool is_vertex = ei == vertex_at;
    const bool is_face = ei == face_at;
    const bool om_read = read_before[ei];
    for (long r = 0; r < e.count; ++r) {
      double point[3] = {0, 0, 0};
      // In the last face record, what follows the vertex indices did not matter to OpenMesh's
      // reader (it stopped there), but for binary data it must not run past the end.
      const bool last_face = is_face && r == e.count - 1;
      size_t tail_start = 0, tail_bytes = 0;
      for (size_t pi = 0; pi < e.properties.size(); ++pi) {
        const PlyProperty& p = e.properties[pi];
        const bool tail = last_face && static_cast<int>(pi) > index_property;
        const bool check = om_read && !tail && soup->deferred.ok();
        if (tail && !ascii) tail_bytes += BinaryBytesRead(p);
        double value;
        if (!p.is_list) {
          if (absl::Status s = next(p.type, e, r, &value); !s.ok()) return s;
          if (is_vertex) {
            for (int c = 0; c < 3; ++c) {
              if (axis_property[c] != static_cast<int>(pi)) continue;
              point[c] = value;
              if (!std::isfinite(value) || std::fabs(value) > std::numeric_limits<float>::max()) {
                return CheckCoordinateValue(value, c, where(), r);
              }
            }
          }
          if (check) {
            soup->Defer(ascii ? CheckAsciiValue(p, tok, where, e.name, r) : misread[ei][pi]);
          }
          continue;
        }
        double count;
        if (absl::Status s = next(p.count_type, e, r, &count); !s.ok()) return s;
        const bool indices = is_face && static_cast<int>(pi) == index_property;
        if (count < 0 || count != std::floor(count) ||
            count * PlySize(p.type) > static_cast<double>(body_bytes)) {
          return absl::InvalidArgumentError(
              absl::StrCat(where(), e.name, " ", r, ": invalid list length ", count));
        }
        if (indices && count < 3) {
          return absl::InvalidArgumentError(absl::StrCat(where(), "face ", r, " has ", count,
                                                         " vertices; a face needs at least 3"));
        }
        if (check && !indices) {
          // OpenMesh took such a list for one value: right only for an empty list (and, in
          // binary, a length type of the values' size).
          if (!ascii) soup->Defer(misread[ei][pi]);
          if (count != 0) {
            soup->Defer(absl::InvalidArgumentError(absl::StrCat(
                where(), e.name, " ", r, ": list '", p.name, "' has ", count,
                " values; lists other than the faces' vertex indices must be empty in the "
                "elements up to the faces")));
          }
        }
        if (check && indices && !ascii) soup->Defer(misread[ei][pi]);
        const long n = static_cast<long>(count);
        for (long k = 0; k < n; ++k) {
          if (absl::Status s = next(p.type, e, r, &value); !s.ok()) return s;
          if (!indices) continue;
          if (value < 0 || value >= num_vertices || value != std::floor(value)) {
            return absl::InvalidArgumentError(
                absl::StrCat(where(), "face ", r, " refers to vertex ", value,
                             ", which is out of range: the data has ", num_vertices,
                             " vertices (valid ids 0..", num_vertices - 1, ")"));
          }
          soup->corners.push_back(static_cast<int32_t>(value));
          if (ascii && om_read && !IsIntegerType(p.type) && soup->deferred.ok()) {
            soup->Defer(CheckAsciiIndex(tok, value, last_face && k == n - 1, where, r));
          }
        }
        if (indices) {
          soup->sizes.push_back(static_cast<int32_t>(n));
          tail_start = cursor.offset();
        }
      }
      if (is_vertex) soup->AddVertex(point[0], point[1], point[2]);
      if (last_face && !ascii && om_read && tail_start + tail_bytes > cursor.data_size()) {
        soup->Defer(absl::InvalidArgumentError(absl::StrCat(
            "byte ", body + tail_start, ": face ", r,
            ": the properties after the last face's "
            "vertex indices are shorter than a reader that takes each list for one value "
            "expects (",
            tail_bytes, " bytes)")));
      }
    }
  }
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<Mesh> ReadPly(absl::string_view bytes, const MeshReadLimits& limits) {
  return mesh_reader_internal::ReadPolygons(
      bytes, "PLY", limits, [&](PolygonSoup* soup) { return ParsePly(bytes, limits, soup); });
}

}  // namespace fuzzygeo
