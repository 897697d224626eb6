#pragma once
// One frame's pose as OpenIGTLink messages, packed by libopenigtlink's own message classes
// (protocol version 2, the newest that Debian's libopenigtlink 1.11 writes; see docs/igtl.md):
//
//   tracked:  TRANSFORM <tool>, TRANSFORM <tip>, TDATA <reference> with both as elements
//   lost:     nothing (PLUS's "send valid transforms only"), or with `status_when_lost` a
//             STATUS <tool> message, code NOT_FOUND, error name the LostReason; the first
//             tracked frame after a loss then sends STATUS OK. A lost tool never gets a
//             TRANSFORM: a receiver cannot tell an old matrix from a new one.
//
// Matrices are float (the protocol's type), millimetres, T_tracker_tool with the camera as
// the tracker; the timestamp is the frame's (Stamp::timestamp, seconds).

#include <cstddef>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include <otrack/core/pose.hpp>
#include <otrack/igtl/device_names.hpp>

#include <igtlStatusMessage.h>
#include <igtlTimeStamp.h>
#include <igtlTrackingDataMessage.h>
#include <igtlTransformMessage.h>

namespace otrack {

struct IgtlContent {
  bool tip = true;                // TRANSFORM and TDATA element for the tip
  bool tdata = true;              // TDATA beside the TRANSFORMs
  bool status_when_lost = false;  // STATUS messages for a lost tool (else nothing is sent)
};

class IgtlMessages {
 public:
  struct Packed {
    const void* data;
    int size;
  };

  IgtlMessages(IgtlNames names, IgtlContent content) : names_(std::move(names)), content_(content) {
    tool_->SetDeviceName(names_.tool.c_str());
    tip_->SetDeviceName(names_.tip.c_str());
    tdata_->SetDeviceName(names_.tdata.c_str());
    status_->SetDeviceName(names_.tool.c_str());
    tool_element_->SetName(names_.tool.c_str());
    tool_element_->SetType(igtl::TrackingDataElement::TYPE_6D);
    tip_element_->SetName(names_.tip.c_str());
    tip_element_->SetType(igtl::TrackingDataElement::TYPE_6D);
    tdata_->AddTrackingDataElement(tool_element_);
    if (content_.tip) tdata_->AddTrackingDataElement(tip_element_);
  }

  // Packs the messages for one pose; the result stays valid until the next call.
  const std::vector<Packed>& pack(const ToolPose& pose) {
    packed_.clear();
    stamp_->SetTime(pose.stamp.timestamp);
    if (!pose.tracked()) {
      if (content_.status_when_lost) {
        reported_lost_ = true;
        const std::string reason(to_string(pose.lost_reason));
        const std::string text = names_.tool + " lost: " + reason;
        status_->SetCode(igtl::StatusMessage::STATUS_NOT_FOUND);
        status_->SetSubCode(0);
        status_->SetErrorName(reason.c_str());
        status_->SetStatusString(text.c_str());
        add(*status_);
      }
      return packed_;
    }
    if (content_.status_when_lost && reported_lost_) {
      reported_lost_ = false;
      status_->SetCode(igtl::StatusMessage::STATUS_OK);
      status_->SetSubCode(0);
      status_->SetErrorName("");
      status_->SetStatusString((names_.tool + " tracked").c_str());
      add(*status_);
    }
    igtl::Matrix4x4 tool;
    igtl::Matrix4x4 tip;
    to_matrix(pose.T_camera_tool.matrix(), tool);
    to_matrix(pose.T_camera_tool.matrix(), tip);
    for (int r = 0; r < 3; ++r) tip[r][3] = static_cast<float>(pose.tip_camera[r]);
    tool_->SetMatrix(tool);
    add(*tool_);
    if (content_.tip) {
      tip_->SetMatrix(tip);
      add(*tip_);
    }
    if (content_.tdata) {
      tool_element_->SetMatrix(tool);
      tip_element_->SetMatrix(tip);
      add(*tdata_);
    }
    return packed_;
  }

  [[nodiscard]] const IgtlNames& names() const noexcept { return names_; }

 private:
  static void to_matrix(const Eigen::Matrix4d& T, igtl::Matrix4x4& m) {
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) m[r][c] = static_cast<float>(T(r, c));
  }

  void add(igtl::MessageBase& message) {
    message.SetTimeStamp(stamp_);
    message.Pack();
    packed_.push_back({message.GetPackPointer(), message.GetPackSize()});
  }

  IgtlNames names_;
  IgtlContent content_;
  igtl::TimeStamp::Pointer stamp_ = igtl::TimeStamp::New();
  igtl::TransformMessage::Pointer tool_ = igtl::TransformMessage::New();
  igtl::TransformMessage::Pointer tip_ = igtl::TransformMessage::New();
  igtl::TrackingDataMessage::Pointer tdata_ = igtl::TrackingDataMessage::New();
  igtl::TrackingDataElement::Pointer tool_element_ = igtl::TrackingDataElement::New();
  igtl::TrackingDataElement::Pointer tip_element_ = igtl::TrackingDataElement::New();
  igtl::StatusMessage::Pointer status_ = igtl::StatusMessage::New();
  std::vector<Packed> packed_;
  bool reported_lost_ = true;  // so that the first tracked frame says OK
};

}  // namespace otrack
