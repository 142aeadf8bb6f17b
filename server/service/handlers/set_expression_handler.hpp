#pragma once
// SetExpression: the face's emotion and its intensity, for every display from now on; and
// Look: where the faces look.
#include "server/service/face_expression.hpp"
#include "server/service/request_handler.hpp"

namespace avspeech {

class SetExpressionHandler final : public RequestHandler {
 public:
  explicit SetExpressionHandler(FaceExpression& expression) : expression_(expression) {}

  std::vector<v1::Request::ActionCase> actions() const override { return {v1::Request::kSetExpression}; }
  Permission permission() const override { return Permission::control; }
  void handle(ServiceClient& client, const v1::Request& request, Reply& reply) override;

 private:
  FaceExpression& expression_;
};

class LookHandler final : public RequestHandler {
 public:
  explicit LookHandler(FaceLookDirection& look) : look_(look) {}

  std::vector<v1::Request::ActionCase> actions() const override { return {v1::Request::kLook}; }
  Permission permission() const override { return Permission::control; }
  void handle(ServiceClient& client, const v1::Request& request, Reply& reply) override;

 private:
  FaceLookDirection& look_;
};

}  // namespace avspeech
