"""The applications of a run, hosted as one run component: each gets its context, its message classes
declared on the radio, its hooks wired (start, steps or its own schedule, deliveries, finish), and every
hook call guarded so that a failure is one line naming the application and the hook (ApplicationError;
run_one then removes the unfinished run folder)."""

from collections.abc import Sequence

from desim.apps.base import Application
from desim.apps.context import AppContext, PerceivedWorld, no_perception
from desim.apps.radio_port import AppRadio
from desim.control.perceived import perceive
from desim.errors import ApplicationError, DesimError
from desim.kernel.env import Priority
from desim.roles import Role


def app_name(app: Application) -> str:
    """The application's name: its `name` attribute, else its class name in lower case."""
    return app.name or type(app).__name__.lower()


class ApplicationHost:
    """Run component (desim.experiment.run): hosts `applications` on the built parts of a run."""

    def __init__(self, parts, applications: Sequence[Application]):
        """`parts`: desim.experiment.assemble.RunParts (SUMO not started yet)."""
        self.parts, self.radio = parts, AppRadio(parts.radio)
        self.hosted: list[tuple[Application, AppContext]] = []
        self._summary: dict[str, object] = {}
        names = [app_name(app) for app in applications]
        for name in names:
            if names.count(name) > 1:
                raise ApplicationError(f"applications: two applications are named {name!r}; give each a name")
        for app, name in zip(applications, names, strict=True):
            self._host(app, name)

    def _host(self, app: Application, name: str) -> None:
        parts = self.parts
        for cls in app.message_classes:
            self.radio.declare(cls)
        ctx = AppContext(
            name=name,
            kernel=parts.kernel,
            world=parts.world,
            bridge=parts.bridge,
            recorder=parts.recorder,
            radio=self.radio,
            perceive=self._perceive if parts.perception.enabled else no_perception,
        )
        self.hosted.append((app, ctx))
        start = parts.kernel.at(0.0, Priority.SUMO_STEP, f"app.{name}.started")
        start.callbacks.append(lambda _e: self._call(app, name, "started", ctx))
        if type(app).on_step is not Application.on_step:
            if app.period_s is None:
                parts.stepper.step_hooks.append(
                    lambda data: self._call(app, name, "on_step", ctx, data.states.t_s)
                )
            else:
                parts.kernel.process(self._every(app, name, ctx))
        for cls in app.subscribes:
            if cls not in self.radio.classes and cls not in ("bsm", "superframe"):
                raise ApplicationError(f"application {name}: subscribes to unknown message class {cls!r}")
            self.radio.subscribe(
                cls, lambda message, a=app, n=name, c=ctx: self._call(a, n, "on_message", c, message)
            )

    def _every(self, app: Application, name: str, ctx: AppContext):
        """The application's own schedule: on_step at k * period_s, k = 1, 2, ..."""
        if not app.period_s or app.period_s <= 0:
            raise ApplicationError(f"application {name}: period_s must be > 0 (got {app.period_s})")
        k = 1
        while True:
            yield self.parts.kernel.at(k * app.period_s, Priority.NORMAL, f"app.{name}.step")
            self._call(app, name, "on_step", ctx, self.parts.kernel.now)
            k += 1

    def _perceive(self, av_id: str, now_s: float) -> PerceivedWorld:
        parts = self.parts
        row = parts.world.index.get(av_id)
        if row is None or parts.world.role[row] != int(Role.AV):
            return no_perception(av_id, now_s)
        fusion_on = parts.radio.enabled and parts.config.fusion.enabled
        seen = perceive(
            [av_id],
            now_s,
            perception=parts.perception,
            corrections=parts.fusion.corrections if fusion_on else None,
            window_s=parts.config.fusion.window_s,
        )
        return PerceivedWorld(seen.xy_m, seen.vel_mps, seen.from_fusion)

    @staticmethod
    def _call(app: Application, name: str, hook: str, *args):
        try:
            return getattr(app, hook)(*args)
        except DesimError:
            raise
        except Exception as exc:
            first = (str(exc).splitlines() or [""])[0]
            raise ApplicationError(
                f"application {name}: {hook} raised {type(exc).__name__}: {first}"
            ) from exc

    def finish(self) -> None:
        """After the run: every application's finished(), its keys prefixed with its name."""
        for app, ctx in self.hosted:
            keys = self._call(app, ctx.name, "finished", ctx) or {}
            if not isinstance(keys, dict):
                raise ApplicationError(
                    f"application {ctx.name}: finished returned {type(keys).__name__}, not a dict"
                )
            self._summary.update({f"{ctx.name}_{key}": value for key, value in keys.items()})

    def summary(self) -> dict[str, object]:
        return dict(self._summary)
