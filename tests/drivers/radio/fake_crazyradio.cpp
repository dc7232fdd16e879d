// The usbdevfs plumbing of the fake Crazyradio: the umockdev testbed and device, the ioctls and
// their URBs. What the dongle and the vehicle answer is in fake_dongle.cpp.
#include "tests/drivers/radio/fake_crazyradio.hpp"

#include <cerrno>
#include <chrono>
#include <cstddef>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <stdexcept>
#include <thread>
#include <utility>

#include <linux/usbdevice_fs.h>
#include <sys/ioctl.h>
#include <umockdev.h>

#include "tests/drivers/radio/fake_dongle.hpp"

namespace fbpf::tests {

namespace {

constexpr const char* kSysPath = "/sys/devices/pci0000:00/0000:00:14.0/usb1/1-1";
constexpr const char* kDevNode = "/dev/bus/usb/001/002";

std::string hex(const std::vector<std::uint8_t>& bytes) {
  std::string out;
  char two[3];
  for (std::uint8_t b : bytes) {
    std::snprintf(two, sizeof two, "%02X", b);  // umockdev wants upper-case hex
    out += two;
  }
  return out;
}

std::string device_description(std::uint16_t bcd) {
  const std::string d = hex(crazyradio_descriptors(bcd));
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

}  // namespace

struct FakeCrazyradio::Impl {
  explicit Impl(FakeRadioOptions options) : dongle(std::move(options)) {}

  UMockdevTestbed* testbed = nullptr;
  UMockdevIoctlBase* handler = nullptr;

  mutable std::mutex mutex;
  FakeDongle dongle;  // guarded by mutex, as is everything below
  bool plugged = true;
  FakeIoctlCounts ioctls;
  // URBs: submitted IN transfers waiting for an answer, completed ones waiting to be reaped.
  std::deque<UMockdevIoctlData*> pending_in;
  std::deque<UMockdevIoctlData*> completed;
  std::deque<std::vector<std::uint8_t>> in_answers;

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

  void flush_in() {
    while (!pending_in.empty() && !in_answers.empty()) {
      answer_in(pending_in.front(), in_answers.front());
      pending_in.pop_front();
      in_answers.pop_front();
    }
  }

  gboolean handle(UMockdevIoctlClient* client) {
    const unsigned long request = umockdev_ioctl_client_get_request(client);
    UMockdevIoctlData* arg = umockdev_ioctl_client_get_arg(client);
    std::lock_guard lock(mutex);
    ++ioctls.total;
    const auto finish = [client](long result, int error) {
      umockdev_ioctl_client_complete(client, result, error);
      return static_cast<gboolean>(TRUE);  // handled (glib's TRUE is a C++ bool)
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
      const int status = dongle.control(bytes, actual);
      complete_urb(urb_data, status, actual);
    } else if (urb->type == USBDEVFS_URB_TYPE_BULK && urb->endpoint == 0x01) {
      if (dongle.options.bulk_out_delay_us > 0) {
        std::this_thread::sleep_for(std::chrono::microseconds(dongle.options.bulk_out_delay_us));
      }
      if (auto answer = dongle.radio_packet(bytes, static_cast<std::size_t>(urb->buffer_length))) {
        in_answers.push_back(std::move(*answer));
      }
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
    const std::string description = device_description(dongle.options.bcd_device);
    if (!umockdev_testbed_add_from_string(testbed, description.c_str(), &error)) {
      throw std::runtime_error(std::string("umockdev add device: ") + error->message);
    }
  }
};

bool FakeCrazyradio::available() {
  const char* preload = std::getenv("LD_PRELOAD");
  return preload != nullptr && std::strstr(preload, "umockdev-preload") != nullptr;
}

FakeCrazyradio::FakeCrazyradio(FakeRadioOptions options)
    : impl_(std::make_unique<Impl>(std::move(options))) {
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
  return impl_->dongle.requests;
}

std::vector<ControlRequest> FakeCrazyradio::vendor_requests() const {
  std::lock_guard lock(impl_->mutex);
  std::vector<ControlRequest> out;
  for (const auto& r : impl_->dongle.requests) {
    if (r.request_type == 0x40) {
      out.push_back(r);
    }
  }
  return out;
}

void FakeCrazyradio::clear_requests() {
  std::lock_guard lock(impl_->mutex);
  impl_->dongle.requests.clear();
}

FakeRadioState FakeCrazyradio::radio_state() const {
  std::lock_guard lock(impl_->mutex);
  return impl_->dongle.radio;
}

std::vector<std::vector<std::uint8_t>> FakeCrazyradio::air_frames() const {
  std::lock_guard lock(impl_->mutex);
  std::vector<std::vector<std::uint8_t>> out;
  out.reserve(impl_->dongle.air.size());
  for (const AirFrame& f : impl_->dongle.air) {
    out.push_back(f.bytes);
  }
  return out;
}

std::vector<AirFrame> FakeCrazyradio::air_log() const {
  std::lock_guard lock(impl_->mutex);
  return impl_->dongle.air;
}

std::vector<crtp::Packet> FakeCrazyradio::accepted() const {
  std::lock_guard lock(impl_->mutex);
  return impl_->dongle.vehicle.accepted();
}

bool FakeCrazyradio::vehicle_safelink() const {
  std::lock_guard lock(impl_->mutex);
  return impl_->dongle.vehicle.safelink();
}

int FakeCrazyradio::bulk_out_count() const {
  std::lock_guard lock(impl_->mutex);
  return impl_->dongle.bulk_outs;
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
  impl_->dongle.drop_acks = n;
}

void FakeCrazyradio::stall_in(int n) {
  std::lock_guard lock(impl_->mutex);
  impl_->dongle.stall_in = n;
}

void FakeCrazyradio::answer_in_with(std::vector<std::vector<std::uint8_t>> answers) {
  std::lock_guard lock(impl_->mutex);
  impl_->dongle.forced_answers.assign(answers.begin(), answers.end());
}

void FakeCrazyradio::queue_downlink(const crtp::Packet& packet) {
  std::lock_guard lock(impl_->mutex);
  impl_->dongle.vehicle.queue_downlink(packet);
}

void FakeCrazyradio::set_vehicle(const FakeVehicleOptions& vehicle) {
  std::lock_guard lock(impl_->mutex);
  impl_->dongle.vehicle.options = vehicle;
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
    impl_->dongle.radio = FakeRadioState{};
    for (UMockdevIoctlData* d : impl_->completed) {
      g_object_unref(d);
    }
    impl_->completed.clear();
  }
  umockdev_testbed_detach_ioctl(impl_->testbed, kDevNode, nullptr);
  impl_->add_device();
}

}  // namespace fbpf::tests
