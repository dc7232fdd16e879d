#include "tests/drivers/camera/fake_v4l2_device.hpp"

#include <fstream>
#include <mutex>
#include <string>

#include <umockdev.h>

#include "tests/drivers/camera/fake_v4l2_state.hpp"

namespace fbpf::test {

namespace {

gboolean on_ioctl(UMockdevIoctlBase*, UMockdevIoctlClient* client, gpointer state) {
  return static_cast<FakeV4l2Device::State*>(state)->handle(client);
}

void on_vanished(UMockdevIoctlBase*, UMockdevIoctlClient*, gpointer state) {
  // The file handle that owned the queue closed: the kernel stops streaming and frees buffers.
  auto* s = static_cast<FakeV4l2Device::State*>(state);
  std::lock_guard lock(s->mutex);
  s->free_buffers();
}

void on_connected(UMockdevIoctlBase*, UMockdevIoctlClient*, gpointer state) {
  auto* s = static_cast<FakeV4l2Device::State*>(state);
  std::lock_guard lock(s->mutex);
  ++s->counts.opens;
}

}  // namespace

bool FakeV4l2Device::preload_active() {
  std::ifstream maps("/proc/self/maps");
  std::string line;
  while (std::getline(maps, line)) {
    if (line.find("libumockdev-preload") != std::string::npos) return true;
  }
  return false;
}

std::unique_ptr<FakeV4l2Device> FakeV4l2Device::create(const FakeV4l2Config& config,
                                                       const std::string& name) {
  std::unique_ptr<FakeV4l2Device> device(new FakeV4l2Device());
  auto s = std::make_unique<State>();
  s->config = config;
  if (s->config.formats.empty()) s->config.formats = {V4L2_PIX_FMT_YUYV};
  s->name = name;
  s->set_format(s->config.formats.front(), V4L2_FIELD_INTERLACED);
  s->testbed = umockdev_testbed_new();
  gchar* root = umockdev_testbed_get_root_dir(s->testbed);  // a copy: ours to free
  s->node_path = std::string(root) + "/dev/" + name;
  g_free(root);
  s->handler = umockdev_ioctl_base_new();
  g_signal_connect(s->handler, "handle-ioctl", G_CALLBACK(on_ioctl), s.get());
  g_signal_connect(s->handler, "client-vanished", G_CALLBACK(on_vanished), s.get());
  g_signal_connect(s->handler, "client-connected", G_CALLBACK(on_connected), s.get());
  device->state_ = std::move(s);
  device->reappear();
  return device;
}

void FakeV4l2Device::reappear() {
  State& s = *state_;
  const std::string description =
      "P: /devices/pci0000:00/0000:00:14.0/usb1/1-1/1-1:1.0/video4linux/" + s.name +
      "\nN: " + s.name + "=00\nE: DEVNAME=/dev/" + s.name +
      "\nE: SUBSYSTEM=video4linux\nE: MAJOR=81\nE: MINOR=0\nA: name=" +
      "fbpf fake analog grabber\nA: dev=81:0\n";
  GError* error = nullptr;
  if (umockdev_testbed_add_from_string(s.testbed, description.c_str(), &error) == FALSE) {
    const std::string why = error ? error->message : "?";
    if (error) g_error_free(error);
    throw std::runtime_error("umockdev: cannot add the fake V4L2 device: " + why);
  }
  s.syspath = "/sys/devices/pci0000:00/0000:00:14.0/usb1/1-1/1-1:1.0/video4linux/" + s.name;
  if (umockdev_testbed_attach_ioctl(s.testbed, ("/dev/" + s.name).c_str(), s.handler, &error) ==
      FALSE) {
    const std::string why = error ? error->message : "?";
    if (error) g_error_free(error);
    throw std::runtime_error("umockdev: cannot attach the V4L2 ioctl handler: " + why);
  }
  std::lock_guard lock(s.mutex);
  s.free_buffers();
  s.gone = false;
  s.set_format(s.config.formats.front(), V4L2_FIELD_INTERLACED);
}

void FakeV4l2Device::vanish() {
  State& s = *state_;
  {
    std::lock_guard lock(s.mutex);
    s.gone = true;
    s.free_buffers();
  }
  umockdev_testbed_uevent(s.testbed, s.syspath.c_str(), "remove");
  umockdev_testbed_detach_ioctl(s.testbed, ("/dev/" + s.name).c_str(), nullptr);
  umockdev_testbed_remove_device(s.testbed, s.syspath.c_str());
}

FakeV4l2Device::~FakeV4l2Device() {
  if (!state_) return;
  {
    std::lock_guard lock(state_->mutex);
    state_->free_buffers();
  }
  g_object_unref(state_->testbed);
  g_object_unref(state_->handler);
}

std::string FakeV4l2Device::dev_path() const {
  return "/dev/" + state_->name;
}

void FakeV4l2Device::inject(const FakeV4l2Faults& faults) {
  std::lock_guard lock(state_->mutex);
  state_->gap_offset += faults.sequence_gap;
  state_->counts.eagain_pending += faults.eagain;
  state_->counts.eintr_pending += faults.eintr;
  state_->errors += faults.error_frames;
  state_->oversized += faults.oversized_frames;
}

std::vector<FakeFrameRecord> FakeV4l2Device::completed() const {
  std::lock_guard lock(state_->mutex);
  return state_->completed;
}

std::vector<FakeFrameRecord> FakeV4l2Device::dequeued() const {
  std::lock_guard lock(state_->mutex);
  return state_->dequeued;
}

FakeV4l2Counts FakeV4l2Device::counts() const {
  std::lock_guard lock(state_->mutex);
  return state_->counts;
}

}  // namespace fbpf::test
