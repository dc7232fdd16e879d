#include "drivers/mocap/natnet/natnet_receiver.hpp"

#include <utility>

namespace fbpf::drivers::mocap::natnet {

Expected<std::unique_ptr<NatNetReceiver>> NatNetReceiver::start(
    const NatNetOptions& options, core::rt::LatestCell<MocapPose>& out, ReceiverOptions receiver) {
  std::unique_ptr<NatNetReceiver> self(new NatNetReceiver(receiver.event_capacity));
  auto client = NatNetClient::connect(options, out, &NatNetReceiver::push_event, self.get());
  if (!client) {
    return Unexpected(client.error());
  }
  self->client_ = std::move(*client);
  NatNetClient* polled = self->client_.get();
  const std::int64_t wait_ns = receiver.wait_ns;
  auto thread = platform::RtThread::start(std::move(receiver.thread),
                                          [polled, wait_ns](const std::stop_token& stop) {
                                            while (!stop.stop_requested()) {
                                              polled->poll(wait_ns);
                                            }
                                          });
  if (!thread) {
    return Unexpected(thread.error());
  }
  self->thread_.emplace(std::move(*thread));
  return self;
}

void NatNetReceiver::stop() {
  if (thread_) {
    thread_->stop();
  }
}

void NatNetReceiver::push_event(void* self, const NatNetEvent& event) {
  auto* receiver = static_cast<NatNetReceiver*>(self);
  if (!receiver->events_.try_push(event)) {
    receiver->events_dropped_.add();
  }
}

}  // namespace fbpf::drivers::mocap::natnet
