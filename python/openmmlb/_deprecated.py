"""Old snake_case names kept for one release: each warns (DeprecationWarning) and calls the camelCase one."""

import functools
import warnings


def camel(name):
    """snake_case -> camelCase."""
    head, *rest = name.split("_")
    return head + "".join(word[:1].upper() + word[1:] for word in rest)


def _warn(old, new):
    warnings.warn("openmmlb: %s is deprecated and will be removed in the next release; use %s" % (old, new),
                  DeprecationWarning, stacklevel=3)


def functions(namespace, olds):
    """Adds to a module's globals() the alias old -> camel(old) for each old name (looked up when called)."""
    for old in olds:
        new = camel(old)

        def alias(*args, _old=old, _new=new, **kwargs):
            _warn(_old, _new)
            return namespace[_new](*args, **kwargs)

        functools.update_wrapper(alias, namespace[new])
        alias.__name__, alias.__qualname__ = old, old
        alias.__doc__ = "Deprecated: use %s." % new
        alias.deprecated_for = new
        namespace[old] = alias


def methods(cls, olds):
    """Adds to cls the alias method old -> camel(old) for each old name."""
    for old in olds:
        new = camel(old)

        def alias(self, *args, _old=old, _new=new, **kwargs):
            _warn("%s.%s" % (cls.__name__, _old), "%s.%s" % (cls.__name__, _new))
            return getattr(self, _new)(*args, **kwargs)

        alias.__name__, alias.__qualname__ = old, "%s.%s" % (cls.__name__, old)
        alias.__doc__ = "Deprecated: use %s." % new
        alias.deprecated_for = new
        setattr(cls, old, alias)
    return cls
