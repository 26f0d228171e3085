#include "play_ui.h"

#include <imgui.h>

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <cstdio>

namespace dh {

namespace {

// A viseme's label as the phoneme strip writes sounds (IPA): the scans are named in X-SAMPA (the sample's
// 2 9 E O S), which a learner reading the strip's ø œ ɛ ɔ ʃ would not match. Other labels as they are.
std::string ipa_label(const std::string& label) {
  static const std::pair<const char*, const char*> kXSampa[] = {
      {"2", "ø"}, {"9", "œ"}, {"E", "ɛ"}, {"O", "ɔ"}, {"S", "ʃ"}, {"Z", "ʒ"}, {"@", "ə"},
      {"A", "ɑ"}, {"I", "ɪ"}, {"U", "ʊ"}, {"V", "ʌ"}, {"{", "æ"}, {"N", "ŋ"}, {"T", "θ"},
      {"D", "ð"}, {"R", "ʁ"}, {"H", "ɥ"}, {"J", "ɲ"}, {"Y", "ʏ"}};
  for (const auto& [x_sampa, ipa] : kXSampa)
    if (label == x_sampa) return ipa;
  return label;
}

std::string format_time(double t) {
  char text[32];
  std::snprintf(text, sizeof text, "%.2f s", t);
  return text;
}

}  // namespace

void PlayerUi::orbit(ViewState& view, float dx_pixels, float dy_pixels, float wheel) {
  view.yaw_deg = std::fmod(view.yaw_deg - 0.3f * dx_pixels, 360.0f);
  view.pitch_deg = std::clamp(view.pitch_deg + 0.3f * dy_pixels, -80.0f, 80.0f);
  view.zoom = std::clamp(view.zoom * std::pow(1.1f, wheel), 0.25f, 8.0f);
}

void PlayerUi::place_next_window(float x, float y, float width, bool side_panel) const {
  const ImGuiCond when = relayout_ ? ImGuiCond_Always : ImGuiCond_FirstUseEver;
  ImGui::SetNextWindowPos(ImVec2(x, y), when);
  ImGui::SetNextWindowSize(ImVec2(width, 0.0f), when);
  if (side_panel && relayout_) ImGui::SetNextWindowCollapsed(ImGui::GetIO().DisplaySize.x < 1000, when);
}

UiRequests PlayerUi::draw(PlaySession& session, const UiStatus& status, float fps_for_steps) {
  const ImVec2 display = ImGui::GetIO().DisplaySize;
  relayout_ = display.x != laid_out_width_ || display.y != laid_out_height_;
  laid_out_width_ = display.x, laid_out_height_ = display.y;
  draw_modes(session);
  UiRequests requests = draw_playback(session, status, fps_for_steps);
  draw_view(session, status);
  if (session.compare_track() && draw_compare(session)) requests.seeked = true;
  if (!ImGui::GetIO().WantCaptureKeyboard) handle_keys(session, fps_for_steps, requests);
  return requests;
}

void PlayerUi::draw_modes(PlaySession& session) {
  place_next_window(10, 10, 340, true);
  ImGui::Begin("Modes");
  for (int k = 0; k < int(session.modes().size()); ++k) {
    const ModeInfo& m = session.modes()[size_t(k)];
    float sigmas = float(session.mode_sigmas(k));
    char label[96];
    // Two decimals under 1 %: the small modes' shares (0.2 %, 0.04 %) read as 0.0 % at one.
    if (m.explained > 0)
      std::snprintf(label, sizeof label, m.explained >= 0.01 ? "%s (%.1f %%)" : "%s (%.2f %%)",
                    m.name.c_str(), 100.0 * m.explained);
    else std::snprintf(label, sizeof label, "%s", m.name.c_str());
    const float range = float(m.range_sigmas);
    if (ImGui::SliderFloat(label, &sigmas, -range, range, "%+.2f sigma")) session.set_mode(k, sigmas);
  }
  if (ImGui::Button("Reset (mean face)")) session.reset_pose();
  if (!session.visemes().empty()) {
    ImGui::Separator();
    ImGui::TextUnformatted("Visemes");
    int in_row = 0;
    for (const auto& [label, alpha] : session.visemes()) {
      if (in_row++ % 6 != 0) ImGui::SameLine();
      const std::string shown = ipa_label(label) + "##" + label;  // ImGui's id stays the label
      const float fit =
          ImGui::CalcTextSize(shown.c_str(), nullptr, true).x + 2 * ImGui::GetStyle().FramePadding.x;
      if (ImGui::Button(shown.c_str(), ImVec2(std::max(42.0f, fit), 0))) session.set_viseme(label);
      if (ImGui::IsItemHovered()) ImGui::SetTooltip("the scan '%s'", label.c_str());
    }
  }
  ImGui::TextDisabled(session.manual() ? "pose: sliders" : "pose: track");
  ImGui::End();
}

UiRequests PlayerUi::draw_playback(PlaySession& session, const UiStatus& status, float fps_for_steps) {
  UiRequests requests;
  const ImVec2 display = ImGui::GetIO().DisplaySize;
  place_next_window(10, std::max(10.0f, display.y - 165.0f), std::max(300.0f, display.x - 20.0f));
  ImGui::Begin("Playback");
  if (PlaybackClock* clock = session.clock()) {
    if (ImGui::Button(clock->playing() && !session.manual() ? "Pause" : "Play", ImVec2(60, 0))) {
      if (clock->playing() && !session.manual()) clock->pause();
      else {
        session.follow_track();
        clock->play();
      }
      requests.seeked = true;
    }
    ImGui::SameLine();
    if (ImGui::Button("<")) { session.follow_track(); clock->step(-1, fps_for_steps); requests.seeked = true; }
    ImGui::SameLine();
    if (ImGui::Button(">")) { session.follow_track(); clock->step(1, fps_for_steps); requests.seeked = true; }
    ImGui::SameLine();
    float speed = float(clock->speed());
    ImGui::SetNextItemWidth(140);
    if (ImGui::SliderFloat("speed", &speed, 0.1f, 2.0f, "%.2fx")) clock->set_speed(speed);
    ImGui::SameLine();
    if (ImGui::Button("A")) mark_a_ = clock->time();
    ImGui::SameLine();
    if (ImGui::Button("B")) mark_b_ = clock->time();
    ImGui::SameLine();
    const bool looping = clock->loop_range().has_value();
    if (ImGui::Button(looping ? "Loop off" : "Loop A-B")) {
      if (looping) clock->clear_loop();
      else if (mark_a_ >= 0 && mark_b_ > mark_a_) clock->loop(mark_a_, mark_b_);
    }
    ImGui::SameLine();
    ImGui::Text("A %s  B %s  audio: %s", mark_a_ >= 0 ? format_time(mark_a_).c_str() : "-",
                mark_b_ >= 0 ? format_time(mark_b_).c_str() : "-", status.audio.c_str());
    float t = float(clock->time());
    ImGui::SetNextItemWidth(-1);
    if (ImGui::SliderFloat("##time", &t, 0.0f, float(clock->duration()), "%.3f s")) {
      session.follow_track();
      clock->seek(t);
      requests.seeked = true;
    }
    draw_phoneme_strip(session);
  } else {
    ImGui::TextUnformatted("No track: the sliders pose the face. Give --track, --phonemes or --text.");
  }
  if (status.can_say) {
    ImGui::SetNextItemWidth(-80);
    if (ImGui::InputText("say", sentence_, sizeof sentence_, ImGuiInputTextFlags_EnterReturnsTrue) && sentence_[0])
      requests.say = sentence_;
  }
  if (!status.message.empty()) ImGui::TextWrapped("%s", status.message.c_str());
  ImGui::End();
  return requests;
}

// One box per phoneme interval under the timeline, the one sounding now lit, and the play head.
void PlayerUi::draw_phoneme_strip(const PlaySession& session) {
  const auto& strip = session.phoneme_strip();
  const PlaybackClock* clock = session.clock();
  if (strip.empty() || !clock) return;
  ImDrawList* draw = ImGui::GetWindowDrawList();
  const ImVec2 origin = ImGui::GetCursorScreenPos();
  const float width = ImGui::GetContentRegionAvail().x, height = 22.0f;
  const double scale = width / std::max(clock->duration(), 1e-6);
  const double now = clock->time();
  for (const PhonemeInterval& p : strip) {
    const float x0 = origin.x + float(p.start * scale), x1 = origin.x + float(p.end * scale);
    const bool current = now >= p.start && now < p.end;
    const ImU32 fill = current ? IM_COL32(230, 160, 40, 255) : p.label.empty() ? IM_COL32(40, 40, 48, 255)
                                                                                : IM_COL32(70, 90, 130, 255);
    draw->AddRectFilled(ImVec2(x0, origin.y), ImVec2(std::max(x0 + 1.0f, x1 - 1.0f), origin.y + height), fill);
    const ImVec2 text = ImGui::CalcTextSize(p.label.c_str());
    if (!p.label.empty() && text.x + 2 < x1 - x0)
      draw->AddText(ImVec2(0.5f * (x0 + x1) - 0.5f * text.x, origin.y + 3), IM_COL32_WHITE, p.label.c_str());
  }
  const float head = origin.x + float(now * scale);
  draw->AddLine(ImVec2(head, origin.y - 2), ImVec2(head, origin.y + height + 2), IM_COL32(255, 255, 255, 255), 2.0f);
  ImGui::Dummy(ImVec2(width, height));
  ImGui::Text("phoneme: %s", session.current_phoneme().empty() ? "(silence)" : session.current_phoneme().c_str());
}

void PlayerUi::draw_view(PlaySession& session, const UiStatus& status) {
  const ImVec2 display = ImGui::GetIO().DisplaySize;
  place_next_window(std::max(320.0f, display.x - 300.0f), 10, 290, true);
  ImGui::Begin("View");
  for (CameraView p : {CameraView::front, CameraView::three_quarter, CameraView::profile, CameraView::mouth}) {
    if (p == CameraView::three_quarter || p == CameraView::mouth) ImGui::SameLine();
    if (ImGui::RadioButton(camera_view_name(p), session.view.preset == p)) {
      session.view.preset = p;
      session.view.yaw_deg = session.view.pitch_deg = 0;
      session.view.zoom = 1;
    }
  }
  if (ImGui::Button("Reset camera")) {
    session.view.yaw_deg = session.view.pitch_deg = 0;
    session.view.zoom = 1;
  }
  ImGui::Checkbox("texture", &session.view.texture);
  ImGui::SameLine();
  ImGui::Checkbox("wireframe", &session.view.wireframe);
  ImGui::SameLine();
  ImGui::Checkbox("markers", &session.view.markers);
  ImGui::Separator();
  ImGui::Text("%.1f frames/s", status.fps);
  ImGui::TextWrapped("%s", status.device.c_str());
  ImGui::Text("AA: %s", status.antialiasing.c_str());
  ImGui::TextWrapped("present: %s", status.present_mode.c_str());
  ImGui::End();
}

// Colour legend of the heat map: the shader's ramp (face_shading.h heat_color) in sRGB, labelled in mm.
static void draw_heat_legend(float full_scale_mm) {
  ImDrawList* draw = ImGui::GetWindowDrawList();
  const ImVec2 origin = ImGui::GetCursorScreenPos();
  const float width = ImGui::GetContentRegionAvail().x, height = 14.0f;
  constexpr int kSteps = 32;
  for (int i = 0; i < kSteps; ++i) {
    const float t = (i + 0.5f) / kSteps;
    auto channel = [](float c) { return int(255.0f * std::clamp(c, 0.0f, 1.0f)); };  // squared in the shader: ≈ sRGB
    const ImU32 color = IM_COL32(channel(1.5f - std::fabs(4 * t - 3)), channel(1.5f - std::fabs(4 * t - 2)),
                                 channel(1.5f - std::fabs(4 * t - 1)), 255);
    draw->AddRectFilled(ImVec2(origin.x + width * i / kSteps, origin.y),
                        ImVec2(origin.x + width * (i + 1) / kSteps, origin.y + height), color);
  }
  ImGui::Dummy(ImVec2(width, height));
  ImGui::Text("0 mm");
  ImGui::SameLine(0.5f * width - 20);
  ImGui::Text("%.1f", 0.5f * full_scale_mm);
  ImGui::SameLine(width - 50);
  ImGui::Text("%.1f mm", full_scale_mm);
}

bool PlayerUi::draw_compare(PlaySession& session) {
  const ImVec2 display = ImGui::GetIO().DisplaySize;
  place_next_window(std::max(360.0f, display.x - 300.0f), 240, 290);
  // Above the Playback panel (display.y − 165): its table scrolls rather than reach under it.
  ImGui::SetNextWindowSizeConstraints(ImVec2(0, 0),
                                      ImVec2(FLT_MAX, std::max(150.0f, display.y - 165.0f - 250.0f)));
  ImGui::Begin("Compare");
  bool seeked = false;
  ImGui::Checkbox("heat map", &session.view.heat_map);
  ImGui::SameLine();
  ImGui::Checkbox("show compared", &session.view.show_compared);
  ImGui::SliderFloat("scale", &session.view.heat_full_scale_mm, 0.5f, 20.0f, "%.1f mm");
  draw_heat_legend(session.view.heat_full_scale_mm);
  ImGui::Text("difference now: %.2f mm (largest vertex)", session.current_difference_mm());
  if (!session.comparison_note().empty()) {
    ImGui::PushStyleColor(ImGuiCol_Text, ImVec4(1.0f, 0.8f, 0.3f, 1.0f));
    ImGui::TextWrapped("%s", session.comparison_note().c_str());
    ImGui::PopStyleColor();
  }
  ImGui::Separator();
  ImGui::TextUnformatted("where they differ most (click: loop it)");
  if (ImGui::BeginTable("phonemes", 3, ImGuiTableFlags_RowBg | ImGuiTableFlags_ScrollY, ImVec2(0, 180))) {
    ImGui::TableSetupColumn("phoneme");
    ImGui::TableSetupColumn("max mm");
    ImGui::TableSetupColumn("mean mm");
    ImGui::TableHeadersRow();
    int row_id = 0;
    for (const PhonemeDifference& row : session.comparison().by_phoneme) {
      ImGui::TableNextRow();
      ImGui::TableNextColumn();
      char label[96];
      std::snprintf(label, sizeof label, "%s  %.2f s##%d", row.phoneme.empty() ? "(silence)" : row.phoneme.c_str(),
                    row.start, row_id++);
      if (ImGui::Selectable(label, false, ImGuiSelectableFlags_SpanAllColumns) && session.clock() &&
          row.end > row.start) {
        session.follow_track();
        session.clock()->loop(row.start, row.end);
        session.clock()->seek(row.start);
        session.clock()->play();
        seeked = true;
      }
      ImGui::TableNextColumn();
      ImGui::Text("%.2f", row.max_mm);
      ImGui::TableNextColumn();
      ImGui::Text("%.2f", row.mean_mm);
    }
    ImGui::EndTable();
  }
  ImGui::End();
  return seeked;
}

void PlayerUi::handle_keys(PlaySession& session, float fps_for_steps, UiRequests& requests) {
  PlaybackClock* clock = session.clock();
  if (!clock) return;
  if (ImGui::IsKeyPressed(ImGui::GetKeyIndex(ImGuiKey_Space), false)) {
    if (clock->playing() && !session.manual()) clock->pause();
    else {
      session.follow_track();
      clock->play();
    }
    requests.seeked = true;
  }
  const int step = ImGui::IsKeyPressed(ImGui::GetKeyIndex(ImGuiKey_RightArrow)) ? 1
                   : ImGui::IsKeyPressed(ImGui::GetKeyIndex(ImGuiKey_LeftArrow)) ? -1
                                                                                  : 0;
  if (step != 0) {
    session.follow_track();
    clock->step(step, fps_for_steps);
    requests.seeked = true;
  }
  if (ImGui::IsKeyPressed(ImGui::GetKeyIndex(ImGuiKey_Home), false)) {
    clock->seek(0);
    requests.seeked = true;
  }
}

}  // namespace dh
