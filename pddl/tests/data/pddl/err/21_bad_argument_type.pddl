; expect: 9:39 argument `?p` of `at` has type `package`, but parameter `?t` needs `truck`
(define (domain logistics)
  (:requirements :strips :typing)
  (:types truck package location)
  (:predicates (at ?t - truck ?l - location) (in ?p - package ?t - truck))
  (:action unload
    :parameters (?p - package ?t - truck ?l - location)
    :precondition (and (in ?p ?t) (at ?t ?l))
    :effect (and (not (in ?p ?t)) (at ?p ?l))))
