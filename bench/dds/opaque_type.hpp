#pragma once
// The raw floor's topic type: an opaque run of bytes with a fixed bound. Serializing it is the 4-byte CDR
// encapsulation header and one memcpy; deserializing is one memcpy. No per-field CDR work, so what Fast DDS
// needs to move the same number of bytes with the same QoS and transport is what is left.
#include <fastdds/dds/topic/TopicDataType.hpp>
#include <fastdds/rtps/common/SerializedPayload.h>

#include <cstdint>
#include <cstring>
#include <functional>
#include <vector>

namespace kart::bench_dds {

/// One sample: the body that follows the encapsulation header.
struct OpaqueSample {
  std::vector<std::uint8_t> body;
};

class OpaquePubSubType final : public eprosima::fastdds::dds::TopicDataType {
 public:
  static constexpr const char* kTypeName = "kart_bench::OpaqueBytes";

  /// `body_bytes`: the size of every sample's body; the type's bound is exactly that plus the header.
  explicit OpaquePubSubType(std::uint32_t body_bytes) : body_bytes_(body_bytes) {
    setName(kTypeName);
    m_typeSize = body_bytes + kHeader;
    m_isGetKeyDefined = false;
  }

  bool serialize(void* data, eprosima::fastrtps::rtps::SerializedPayload_t* payload) override {
    const auto* s = static_cast<const OpaqueSample*>(data);
    const std::uint32_t length = static_cast<std::uint32_t>(s->body.size()) + kHeader;
    if (length > payload->max_size) return false;
    // CDR_LE encapsulation: 0x00 0x01, options 0x00 0x00.
    payload->data[0] = 0x00;
    payload->data[1] = 0x01;
    payload->data[2] = payload->data[3] = 0x00;
    std::memcpy(payload->data + kHeader, s->body.data(), s->body.size());
    payload->length = length;
    payload->encapsulation = CDR_LE;
    return true;
  }

  bool deserialize(eprosima::fastrtps::rtps::SerializedPayload_t* payload, void* data) override {
    if (payload->length < kHeader) return false;
    auto* s = static_cast<OpaqueSample*>(data);
    s->body.resize(payload->length - kHeader);  // no allocation: every sample has the same size
    std::memcpy(s->body.data(), payload->data + kHeader, s->body.size());
    return true;
  }

  std::function<std::uint32_t()> getSerializedSizeProvider(void* data) override {
    return [data] { return static_cast<std::uint32_t>(static_cast<OpaqueSample*>(data)->body.size()) + kHeader; };
  }

  void* createData() override {
    auto* s = new OpaqueSample();
    s->body.reserve(body_bytes_);
    return s;
  }
  void deleteData(void* data) override { delete static_cast<OpaqueSample*>(data); }
  bool getKey(void*, eprosima::fastrtps::rtps::InstanceHandle_t*, bool) override { return false; }
  // Bounded (a fixed maximum size): what data-sharing needs. Not plain: a vector is not a flat layout.
  bool is_bounded() const override { return true; }

 private:
  static constexpr std::uint32_t kHeader = 4;
  std::uint32_t body_bytes_;
};

}  // namespace kart::bench_dds
