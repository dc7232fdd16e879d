#include "tests/drivers/radio/fake_crazyradio.hpp"

#include <cerrno>
#include <chrono>
#include <cstddef>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <stdexcept>
#include <string_view>
#include <thread>

#include <linux/usbdevice_fs.h>
#include <sys/ioctl.h>
#include <time.h>
#include <umockdev.h>

#include "core/common/units.hpp"

namespace fbpf::tests {

namespace {

constexpr const char* kSysPath = "/sys/devices/pci0000:00/0000:00:14.0/usb1/1-1";
constexpr const char* kDevNode = "/dev/bus/usb/001/002";
constexpr std::uint8_t kUpBit = 0x08;
constexpr std::uint8_t kDownBit = 0x04;
constexpr std::size_t kSetupBytes = 8;
constexpr std::size_t kInlineHeaderBytes = 8;

std::int64_t monotonic_ns() {
  using core::kNsPerS;
  timespec t{};
  clock_gettime(CLOCK_MONOTONIC, &t);
  return std::int64_t{t.tv_sec} * kNsPerS + t.tv_nsec;
}

std::string hex(const std::vector<std::uint8_t>& bytes) {
  std::string out;
  char two[3];
  for (std::uint8_t b : bytes) {
    std::snprintf(two, sizeof two, "%02X", b);  // umockdev wants upper-case hex
    out += two;
  }
  return out;
}

// Device, configuration, interface (vendor class) and the two bulk endpoints of a Crazyradio.
std::vector<std::uint8_t> descriptors(std::uint16_t bcd) {
  return {0x12,
          0x01,
          0x00,
          0x02,
          0x00,
          0x00,
          0x00,
          0x40,
          0x15,
          0x19,
          0x77,
          0x77,
          static_cast<std::uint8_t>(bcd & 0xFF),
          static_cast<std::uint8_t>(bcd >> 8),
          0x01,
          0x02,
          0x03,
          0x01,
          0x09,
          0x02,
          0x20,
          0x00,
          0x01,
          0x01,
          0x00,
          0x80,
          0x32,
          0x09,
          0x04,
          0x00,
          0x00,
          0x02,
          0xFF,
          0x00,
          0x00,
          0x00,
          0x07,
          0x05,
          0x81,
          0x02,
          0x40,
          0x00,
          0x00,
          0x07,
          0x05,
          0x01,
          0x02,
          0x40,
          0x00,
          0x00};
}

std::string device_description(std::uint16_t bcd) {
  const std::string d = hex(descriptors(bcd));
  char bcd_text[8];
  std::snprintf(bcd_text, sizeof bcd_text, "%04x", bcd);
  return std::string("P: /devices/pci0000:00/0000:00:14.0/usb1/1-1\n") + "N: bus/usb/001/002=" + d +
         "\n" +
         "E: DEVNAME=/dev/bus/usb/001/002\nE: DEVTYPE=usb_device\nE: DRIVER=usb\n"
         "E: BUSNUM=001\nE: DEVNUM=002\nE: MAJOR=189\nE: MINOR=1\nE: SUBSYSTEM=usb\n"
         "E: ID_VENDOR_ID=1915\nE: ID_MODEL_ID=7777\n"
         "A: idVendor=1915\\n\nA: idProduct=7777\\n\nA: bcdDevice=" +
         bcd_text +
         "\\n\nA: busnum=1\\n\nA: devnum=2\\n\nA: speed=12\\n\n"
         "A: bConfigurationValue=1\\n\nA: bNumConfigurations=1\\n\n"
         "H: descriptors=" +
         d + "\n";
}

std::vector<std::uint8_t> string_descriptor(std::string_view text) {
  std::vector<std::uint8_t> out{static_cast<std::uint8_t>(2 + 2 * text.size()), 0x03};
  for (char c : text) {
    out.push_back(static_cast<std::uint8_t>(c));
    out.push_back(0);
  }
  return out;
}

// The simulated Crazyflie behind the radio: nRF51 safelink and the STM32 services we need.
struct Vehicle {
  FakeVehicleOptions options;
  bool safelink = false;
  std::uint8_t last_up = 1;  // up bit of the last accepted uplink
  std::uint8_t down = 1;     // down bit of the last downlink sent
  std::vector<std::uint8_t> last_downlink{0xF3};
  std::deque<crtp::Packet> queue;
  std::vector<crtp::Packet> accepted;

  void reply(std::uint8_t header, std::vector<std::uint8_t> data) {
    crtp::Packet p;
    p.header = header;
    p.size = static_cast<std::uint8_t>(std::min(data.size(), crtp::kMaxDataBytes));
    std::memcpy(p.data.data(), data.data(), p.size);
    queue.push_back(p);
  }

  void deliver(const crtp::Packet& p) {
    if (p.is_null()) {
      return;
    }
    accepted.push_back(p);
    if (p.is(crtp::Port::kLink, 0)) {
      queue.push_back(p);  // echo
    } else if (p.is(crtp::Port::kLink, 1)) {
      std::vector<std::uint8_t> banner(30, 0);
      std::memcpy(banner.data(), "Bitcraze Crazyflie", 18);
      reply(0xFD, banner);
    } else if (p.is(crtp::Port::kPlatform, 1) && p.size >= 1 && p.data[0] == 0x00) {
      const auto v = static_cast<std::uint32_t>(options.protocol_version);
      reply(0xDD, {0x00, static_cast<std::uint8_t>(v), static_cast<std::uint8_t>(v >> 8),
                   static_cast<std::uint8_t>(v >> 16), static_cast<std::uint8_t>(v >> 24)});
    } else if (p.is(crtp::Port::kPlatform, 1) && p.size >= 1 && p.data[0] == 0x01) {
      std::vector<std::uint8_t> text{0x01};
      text.insert(text.end(), options.firmware.begin(), options.firmware.end());
      reply(0xDD, text);
    } else if (p.is(crtp::Port::kSupervisor, 1) && p.size >= 2 && p.data[0] == 0x01) {
      reply(0x9D, {0x81, 0x01, p.data[1]});
    }
  }

  // One radio packet heard on our address: returns the ack payload.
  std::vector<std::uint8_t> receive(const std::vector<std::uint8_t>& frame) {
    crtp::Packet p = *crtp::packet_from_frame(frame);
    if (p.is_null() && p.size >= 2 && p.data[0] == 0x05) {  // safelink on/off (nRF51 side)
      safelink = p.data[1] == 1;
      last_up = 1;
      down = 1;
      return frame;  // echoed in the ack
    }
    // The ack payload is loaded before the packet arrives (ESB): a reply to this packet comes
    // in a later ack, as from a real Crazyflie.
    if (!safelink) {
      auto ack = next_downlink(false);
      deliver(p);
      return ack;
    }
    const std::uint8_t host_down = (p.header & kDownBit) != 0 ? 1 : 0;
    if (host_down != down) {
      down = host_down;
      last_downlink = next_downlink(true);
    }
    const std::uint8_t up = (p.header & kUpBit) != 0 ? 1 : 0;
    if (up != last_up) {
      last_up = up;
      deliver(p);
    }
    return last_downlink;
  }

  std::vector<std::uint8_t> next_downlink(bool with_down_bit) {
    std::vector<std::uint8_t> out;
    if (queue.empty()) {
      out.push_back(0xF3);
    } else {
      const crtp::Packet p = queue.front();
      queue.pop_front();
      out.resize(p.frame_size());
      p.write_frame(out);
    }
    if (with_down_bit) {
      out[0] = static_cast<std::uint8_t>((out[0] & ~kDownBit) | (down != 0 ? kDownBit : 0));
    }
    return out;
  }
};

}  // namespace

struct FakeCrazyradio::Impl {
  FakeRadioOptions options;
  UMockdevTestbed* testbed = nullptr;
  UMockdevIoctlBase* handler = nullptr;

  mutable std::mutex mutex;
  FakeRadioState radio;
  Vehicle vehicle;
  bool plugged = true;
  std::vector<ControlRequest> requests;
  std::vector<AirFrame> air;
  FakeIoctlCounts ioctls;
  int bulk_outs = 0;
  int drop_acks = 0;
  int stall_in = 0;
  // URBs: submitted IN transfers waiting for an answer, completed ones waiting to be reaped.
  std::deque<UMockdevIoctlData*> pending_in;
  std::deque<UMockdevIoctlData*> completed;
  std::deque<std::vector<std::uint8_t>> in_answers;
  std::deque<std::vector<std::uint8_t>> forced_answers;

  static gboolean on_ioctl(UMockdevIoctlBase* /*base*/, UMockdevIoctlClient* client,
                           gpointer self) {
    return static_cast<Impl*>(self)->handle(client);
  }

  static usbdevfs_urb* urb_of(UMockdevIoctlData* data) {
    return reinterpret_cast<usbdevfs_urb*>(data->data);
  }

  void complete_urb(UMockdevIoctlData* urb_data, int status, int actual) {
    usbdevfs_urb* urb = urb_of(urb_data);
    urb->status = status;
    urb->actual_length = actual;
    completed.push_back(urb_data);
  }

  void answer_in(UMockdevIoctlData* urb_data, const std::vector<std::uint8_t>& bytes) {
    usbdevfs_urb* urb = urb_of(urb_data);
    const std::size_t n = std::min(bytes.size(), static_cast<std::size_t>(urb->buffer_length));
    if (n > 0) {  // an empty answer has no data pointer to copy from
      std::memcpy(urb->buffer, bytes.data(), n);
    }
    complete_urb(urb_data, 0, static_cast<int>(n));
  }

  // Queues the IN answer for one radio packet; no answer at all in legacy no-ack mode.
  void radio_packet(const std::uint8_t* bytes, std::size_t size) {
    const std::int64_t t_ns = monotonic_ns();
    ++bulk_outs;
    std::vector<std::uint8_t> frame(bytes, bytes + size);
    if (radio.inline_mode) {
      if (size < kInlineHeaderBytes) {
        return;
      }
      radio.datarate = bytes[1] & 0x03;
      radio.ack_enabled = (bytes[1] & 0x10) != 0;
      radio.channel = bytes[2];
      radio.address = 0;
      for (std::size_t i = 0; i < 5; ++i) {
        radio.address = (radio.address << 8) | bytes[3 + i];
      }
      frame.assign(bytes + kInlineHeaderBytes, bytes + std::min<std::size_t>(size, bytes[0]));
    }
    const bool heard = !frame.empty() && frame.size() <= crtp::kMaxFrameBytes &&
                       !radio.cont_carrier && radio.channel == vehicle.options.channel &&
                       radio.datarate == vehicle.options.datarate &&
                       radio.address == vehicle.options.address;
    std::vector<std::uint8_t> payload;
    bool acked = false;
    if (heard) {
      air.push_back({t_ns, frame});
      payload = vehicle.receive(frame);
      acked = radio.ack_enabled;
      if (drop_acks > 0) {
        --drop_acks;
        acked = false;
      }
    }
    const auto status = static_cast<std::uint8_t>(
        acked ? (0x01 | 0x02 | (vehicle.options.retries & 0x0F) << 4) : 0x00);
    std::vector<std::uint8_t> answer;
    if (radio.inline_mode) {
      answer = {0, status};
      if (acked) {
        answer.insert(answer.end(), payload.begin(), payload.end());
      }
      answer[0] = static_cast<std::uint8_t>(answer.size());
    } else if (radio.ack_enabled) {
      answer = {status};
      if (acked) {
        answer.insert(answer.end(), payload.begin(), payload.end());
      }
    } else {
      return;
    }
    if (stall_in > 0) {
      --stall_in;
      return;
    }
    if (!forced_answers.empty()) {
      answer = std::move(forced_answers.front());
      forced_answers.pop_front();
    }
    in_answers.push_back(answer);
  }

  void flush_in() {
    while (!pending_in.empty() && !in_answers.empty()) {
      answer_in(pending_in.front(), in_answers.front());
      pending_in.pop_front();
      in_answers.pop_front();
    }
  }

  // Returns the URB status: 0, or -EPIPE for a stall.
  int control(UMockdevIoctlData* urb_data, std::uint8_t* buffer, int& actual) {
    struct {
      std::uint8_t bRequestType, bRequest;
      std::uint16_t wValue, wIndex, wLength;
    } setup{buffer[0], buffer[1], static_cast<std::uint16_t>(buffer[2] | buffer[3] << 8),
            static_cast<std::uint16_t>(buffer[4] | buffer[5] << 8),
            static_cast<std::uint16_t>(buffer[6] | buffer[7] << 8)};
    ControlRequest r{setup.bRequestType, setup.bRequest, setup.wValue, setup.wIndex, {}};
    const bool in = (setup.bRequestType & 0x80) != 0;
    if (!in) {
      r.data.assign(buffer + kSetupBytes, buffer + kSetupBytes + setup.wLength);
    }
    requests.push_back(r);
    (void)urb_data;
    actual = 0;
    if (setup.bRequestType == 0x80 && setup.bRequest == 0x06) {  // GET_DESCRIPTOR
      std::vector<std::uint8_t> reply;
      const std::uint8_t kind = static_cast<std::uint8_t>(setup.wValue >> 8);
      const std::uint8_t index = static_cast<std::uint8_t>(setup.wValue & 0xFF);
      if (kind == 0x03 && index == 0) {
        reply = {0x04, 0x03, 0x09, 0x04};
      } else if (kind == 0x03 && index == 1) {
        reply = string_descriptor("Bitcraze AB");
      } else if (kind == 0x03 && index == 2) {
        reply = string_descriptor("Crazyradio PA USB Dongle");
      } else if (kind == 0x03 && index == 3) {
        reply = string_descriptor(options.serial);
      } else if (kind == 0x01) {
        reply = descriptors(options.bcd_device);
        reply.resize(18);
      } else {
        return -EPIPE;
      }
      const std::size_t n = std::min<std::size_t>(reply.size(), setup.wLength);
      std::memcpy(buffer + kSetupBytes, reply.data(), n);
      actual = static_cast<int>(n);
      return 0;
    }
    if (setup.bRequestType != 0x40) {
      return -EPIPE;
    }
    const bool radio2 = (options.bcd_device >> 8) >= 0x05 && (options.bcd_device >> 8) != 0x99;
    switch (setup.bRequest) {
      case 0x01:
        if (setup.wValue <= 125) {
          radio.channel = static_cast<std::uint8_t>(setup.wValue);
        }
        radio.inline_mode = false;
        break;
      case 0x02:
        if (setup.wLength == 5) {
          radio.address = 0;
          for (std::size_t i = 0; i < 5; ++i) {
            radio.address = (radio.address << 8) | r.data[i];
          }
        }
        radio.inline_mode = false;
        break;
      case 0x03:
        radio.datarate = static_cast<std::uint8_t>(setup.wValue);
        radio.inline_mode = false;
        break;
      case 0x04:
        radio.power = static_cast<std::uint8_t>(setup.wValue);
        break;
      case 0x05:
        radio.ard = static_cast<std::uint8_t>(setup.wValue);
        break;
      case 0x06:
        radio.arc = static_cast<std::uint8_t>(setup.wValue);
        break;
      case 0x10:
        radio.ack_enabled = setup.wValue != 0;
        radio.inline_mode = false;
        break;
      case 0x20:
        radio.cont_carrier = setup.wValue != 0;
        break;
      case 0x23:
        if (!radio2 || options.bcd_device < 0x0501 || setup.wValue > 1) {
          return -EPIPE;
        }
        radio.inline_mode = setup.wValue == 1;
        break;
      default:
        return -EPIPE;
    }
    return 0;
  }

  gboolean handle(UMockdevIoctlClient* client) {
    const unsigned long request = umockdev_ioctl_client_get_request(client);
    UMockdevIoctlData* arg = umockdev_ioctl_client_get_arg(client);
    std::lock_guard lock(mutex);
    ++ioctls.total;
    const auto finish = [client](long result, int error) {
      umockdev_ioctl_client_complete(client, result, error);
      return TRUE;
    };
    if (request == USBDEVFS_REAPURB || request == USBDEVFS_REAPURBNDELAY) {
      if (completed.empty()) {
        ++ioctls.empty_reaps;
        return finish(-1, plugged ? EAGAIN : ENODEV);
      }
      ++ioctls.reaps;
      UMockdevIoctlData* urb_data = completed.front();
      completed.pop_front();
      UMockdevIoctlData* pointer = umockdev_ioctl_data_resolve(arg, 0, sizeof(void*), nullptr);
      umockdev_ioctl_data_set_ptr(pointer, 0, urb_data);
      g_object_unref(pointer);
      g_object_unref(urb_data);
      return finish(0, 0);
    }
    if (!plugged) {
      return finish(-1, ENODEV);
    }
    switch (request) {
      case USBDEVFS_GET_CAPABILITIES: {
        UMockdevIoctlData* caps = umockdev_ioctl_data_resolve(arg, 0, sizeof(guint32), nullptr);
        const guint32 value = USBDEVFS_CAP_BULK_CONTINUATION | USBDEVFS_CAP_NO_PACKET_SIZE_LIM |
                              USBDEVFS_CAP_REAP_AFTER_DISCONNECT | USBDEVFS_CAP_ZERO_PACKET;
        std::memcpy(caps->data, &value, sizeof value);
        g_object_unref(caps);
        return finish(0, 0);
      }
      case USBDEVFS_CLAIMINTERFACE:
      case USBDEVFS_RELEASEINTERFACE:
      case USBDEVFS_SETCONFIGURATION:
      case USBDEVFS_SETINTERFACE:
      case USBDEVFS_CLEAR_HALT:
      case USBDEVFS_RESET:
      case USBDEVFS_RESETEP:
        return finish(0, 0);
      case USBDEVFS_GETDRIVER:
        return finish(-1, ENODATA);
      case USBDEVFS_DISCARDURB: {
        // The argument is the client's URB pointer itself.
        gulong target = 0;
        std::memcpy(&target, arg->data, sizeof target);
        for (auto it = pending_in.begin(); it != pending_in.end(); ++it) {
          if ((*it)->client_addr == target) {
            complete_urb(*it, -ENOENT, 0);
            pending_in.erase(it);
            return finish(0, 0);
          }
        }
        return finish(-1, EINVAL);
      }
      case USBDEVFS_SUBMITURB:
        ++ioctls.submits;
        return submit(arg) ? finish(0, 0) : finish(-1, EINVAL);
      default:
        return finish(-1, ENOTTY);
    }
  }

  bool submit(UMockdevIoctlData* arg) {
    UMockdevIoctlData* urb_data =
        umockdev_ioctl_data_resolve(arg, 0, sizeof(usbdevfs_urb), nullptr);
    if (urb_data == nullptr) {
      return false;
    }
    usbdevfs_urb* urb = urb_of(urb_data);
    UMockdevIoctlData* buffer = umockdev_ioctl_data_resolve(
        urb_data, offsetof(usbdevfs_urb, buffer), static_cast<gsize>(urb->buffer_length), nullptr);
    if (buffer == nullptr) {
      g_object_unref(urb_data);
      return false;
    }
    g_object_unref(buffer);  // urb_data keeps the resolved child alive
    urb = urb_of(urb_data);
    auto* bytes = static_cast<std::uint8_t*>(urb->buffer);
    if (urb->type == USBDEVFS_URB_TYPE_CONTROL) {
      int actual = 0;
      const int status = control(urb_data, bytes, actual);
      complete_urb(urb_data, status, actual);
    } else if (urb->type == USBDEVFS_URB_TYPE_BULK && urb->endpoint == 0x01) {
      if (options.bulk_out_delay_us > 0) {
        std::this_thread::sleep_for(std::chrono::microseconds(options.bulk_out_delay_us));
      }
      radio_packet(bytes, static_cast<std::size_t>(urb->buffer_length));
      complete_urb(urb_data, 0, urb->buffer_length);
      flush_in();
    } else if (urb->type == USBDEVFS_URB_TYPE_BULK && urb->endpoint == 0x81) {
      pending_in.push_back(urb_data);
      flush_in();
    } else {
      complete_urb(urb_data, -EPIPE, 0);
    }
    return true;
  }

  void add_device() {
    GError* error = nullptr;
    if (!umockdev_testbed_attach_ioctl(testbed, kDevNode, handler, &error)) {
      throw std::runtime_error(std::string("umockdev attach_ioctl: ") + error->message);
    }
    const std::string description = device_description(options.bcd_device);
    if (!umockdev_testbed_add_from_string(testbed, description.c_str(), &error)) {
      throw std::runtime_error(std::string("umockdev add device: ") + error->message);
    }
  }
};

bool FakeCrazyradio::available() {
  const char* preload = std::getenv("LD_PRELOAD");
  return preload != nullptr && std::strstr(preload, "umockdev-preload") != nullptr;
}

FakeCrazyradio::FakeCrazyradio(FakeRadioOptions options) : impl_(std::make_unique<Impl>()) {
  impl_->options = std::move(options);
  impl_->vehicle.options = impl_->options.vehicle;
  impl_->testbed = umockdev_testbed_new();
  impl_->handler = umockdev_ioctl_base_new();
  g_signal_connect_data(impl_->handler, "handle-ioctl",
                        reinterpret_cast<GCallback>(&Impl::on_ioctl), impl_.get(), nullptr,
                        G_CONNECT_AFTER);
  impl_->add_device();
}

FakeCrazyradio::~FakeCrazyradio() {
  {
    std::lock_guard lock(impl_->mutex);
    for (UMockdevIoctlData* d : impl_->pending_in) {
      g_object_unref(d);
    }
    for (UMockdevIoctlData* d : impl_->completed) {
      g_object_unref(d);
    }
    impl_->pending_in.clear();
    impl_->completed.clear();
  }
  g_object_unref(impl_->testbed);
  g_object_unref(impl_->handler);
}

std::vector<ControlRequest> FakeCrazyradio::control_requests() const {
  std::lock_guard lock(impl_->mutex);
  return impl_->requests;
}

std::vector<ControlRequest> FakeCrazyradio::vendor_requests() const {
  std::lock_guard lock(impl_->mutex);
  std::vector<ControlRequest> out;
  for (const auto& r : impl_->requests) {
    if (r.request_type == 0x40) {
      out.push_back(r);
    }
  }
  return out;
}

void FakeCrazyradio::clear_requests() {
  std::lock_guard lock(impl_->mutex);
  impl_->requests.clear();
}

FakeRadioState FakeCrazyradio::radio_state() const {
  std::lock_guard lock(impl_->mutex);
  return impl_->radio;
}

std::vector<std::vector<std::uint8_t>> FakeCrazyradio::air_frames() const {
  std::lock_guard lock(impl_->mutex);
  std::vector<std::vector<std::uint8_t>> out;
  out.reserve(impl_->air.size());
  for (const AirFrame& f : impl_->air) {
    out.push_back(f.bytes);
  }
  return out;
}

std::vector<AirFrame> FakeCrazyradio::air_log() const {
  std::lock_guard lock(impl_->mutex);
  return impl_->air;
}

std::vector<crtp::Packet> FakeCrazyradio::accepted() const {
  std::lock_guard lock(impl_->mutex);
  return impl_->vehicle.accepted;
}

bool FakeCrazyradio::vehicle_safelink() const {
  std::lock_guard lock(impl_->mutex);
  return impl_->vehicle.safelink;
}

int FakeCrazyradio::bulk_out_count() const {
  std::lock_guard lock(impl_->mutex);
  return impl_->bulk_outs;
}

FakeIoctlCounts FakeCrazyradio::ioctl_counts() const {
  std::lock_guard lock(impl_->mutex);
  return impl_->ioctls;
}

const char* FakeCrazyradio::device_node() {
  return kDevNode;
}

void FakeCrazyradio::drop_acks(int n) {
  std::lock_guard lock(impl_->mutex);
  impl_->drop_acks = n;
}

void FakeCrazyradio::stall_in(int n) {
  std::lock_guard lock(impl_->mutex);
  impl_->stall_in = n;
}

void FakeCrazyradio::answer_in_with(std::vector<std::vector<std::uint8_t>> answers) {
  std::lock_guard lock(impl_->mutex);
  impl_->forced_answers.assign(answers.begin(), answers.end());
}

void FakeCrazyradio::queue_downlink(const crtp::Packet& packet) {
  std::lock_guard lock(impl_->mutex);
  impl_->vehicle.queue.push_back(packet);
}

void FakeCrazyradio::set_vehicle(const FakeVehicleOptions& vehicle) {
  std::lock_guard lock(impl_->mutex);
  impl_->vehicle.options = vehicle;
}

void FakeCrazyradio::unplug() {
  {
    std::lock_guard lock(impl_->mutex);
    impl_->plugged = false;
    // The kernel completes what was in flight with ENODEV.
    for (UMockdevIoctlData* d : impl_->pending_in) {
      impl_->complete_urb(d, -ENODEV, 0);
    }
    impl_->pending_in.clear();
    impl_->in_answers.clear();
  }
  umockdev_testbed_uevent(impl_->testbed, kSysPath, "remove");
  umockdev_testbed_remove_device(impl_->testbed, kSysPath);
}

void FakeCrazyradio::replug() {
  {
    std::lock_guard lock(impl_->mutex);
    impl_->plugged = true;
    impl_->radio = FakeRadioState{};
    for (UMockdevIoctlData* d : impl_->completed) {
      g_object_unref(d);
    }
    impl_->completed.clear();
  }
  umockdev_testbed_detach_ioctl(impl_->testbed, kDevNode, nullptr);
  impl_->add_device();
}

}  // namespace fbpf::tests
